// The inner loop of a synaptic slice (functional_synaptic.h): for one output position, the weight
// rows of its non-zero input codes added into the position's accumulators, the event-driven
// accumulation of docs/architecture.md. The sums are integers, so they do not depend on the order
// or the vector width: each entry point is compiled for AVX2 and for baseline x86-64 (GCC function
// multi-versioning, chosen once when the program loads) and both give the same bits.
#pragma once

#include <cstdint>

namespace sim {

// A non-zero input code and where its weight row starts in the transposed weight table.
struct SynapseEvent {
  int64_t row = 0;
  int32_t code = 0;
};

// acc[o] += sum over the events e of e.code x w[e.row + o], for o in [0, n). The caller bounds
// the sum so that every partial sum fits the accumulator type (functional_synaptic.cpp).
void accumulate_events(int16_t* acc, int64_t n, const int16_t* w, const SynapseEvent* events,
                       int64_t count);
void accumulate_events(int32_t* acc, int64_t n, const int16_t* w, const SynapseEvent* events,
                       int64_t count);
void accumulate_events(int64_t* acc, int64_t n, const int16_t* w, const SynapseEvent* events,
                       int64_t count);
void accumulate_events(int32_t* acc, int64_t n, const int32_t* w, const SynapseEvent* events,
                       int64_t count);
void accumulate_events(int64_t* acc, int64_t n, const int32_t* w, const SynapseEvent* events,
                       int64_t count);

}  // namespace sim
