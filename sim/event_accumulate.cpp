#include "sim/event_accumulate.h"

namespace sim {
namespace {

// One definition for every accumulator and weight type; inlined into each multi-versioned entry
// point below, so the compiler vectorises it for that entry's instruction set. A spike (code 1)
// adds the row; any other code scales it in the accumulator's type.
template <class Acc, class W>
[[gnu::always_inline]] inline void add_rows(Acc* __restrict acc, int64_t n,
                                            const W* __restrict w, const SynapseEvent* events,
                                            int64_t count) {
  for (int64_t e = 0; e < count; ++e) {
    const W* __restrict row = w + events[e].row;
    const int32_t code = events[e].code;
    if (code == 1) {
      for (int64_t o = 0; o < n; ++o) acc[o] = static_cast<Acc>(acc[o] + row[o]);
    } else {
      const auto v = static_cast<Acc>(code);
      for (int64_t o = 0; o < n; ++o) acc[o] = static_cast<Acc>(acc[o] + v * static_cast<Acc>(row[o]));
    }
  }
}

}  // namespace

#define NEUROTILE_ACCUMULATE(ACC, W)                                                          \
  __attribute__((target_clones("avx2", "default"))) void accumulate_events(                \
      ACC* acc, int64_t n, const W* w, const SynapseEvent* events, int64_t count) {          \
    add_rows(acc, n, w, events, count);                                                       \
  }

NEUROTILE_ACCUMULATE(int16_t, int16_t)
NEUROTILE_ACCUMULATE(int32_t, int16_t)
NEUROTILE_ACCUMULATE(int64_t, int16_t)
NEUROTILE_ACCUMULATE(int32_t, int32_t)
NEUROTILE_ACCUMULATE(int64_t, int32_t)

#undef NEUROTILE_ACCUMULATE

}  // namespace sim
