// Single synaptic layers of libero's shapes (models/libero.json; the layer table of
// `neurotile compile --json`) in fixed-point form, with inputs at libero's measured firing rates,
// for the kernel benchmarks. Each layer is a tiny graph, input -> neuron -> conv2d or linear,
// with uniform random weights, quantized by passes::quantize at the tianjic profile's widths
// (8-bit weights, 24-bit membranes); the benchmark runs its nodes one at a time through
// ir::kernels::run_kernel, the fixed-point interpreter's path.
#pragma once

#include <cstdint>
#include <string>

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace bench {

// Firing rates of main's `neurotile simulate` of the demo's libero binary (firing_rates of its
// JSON, synthetic checkpoint seed 0, synthetic observation seed 0; 2026-12-20): SVE multispike
// counts and SIE LIF spikes. A synthetic checkpoint's rates, not a trained model's.
inline constexpr double kSveRate = 0.150;
inline constexpr double kSieRate = 0.126;
inline constexpr double kMwsfRate = 0.148;

struct ConvShape {
  std::string name;  // the libero layer it copies
  int64_t in = 0, out = 0, size = 0;  // channels in and out, input height = width
  int64_t kernel = 1, stride = 1, padding = 0, groups = 1;
};

struct LinearShape {
  std::string name;
  int64_t tokens = 0, in = 0, out = 0;
};

struct SynapticLayer {
  ir::Graph graph;       // x (real, fixed) -> neuron -> layer, fixed-point form
  int32_t neuron = 1;    // the multispike (conv) or lif (linear) node
  int32_t layer = 2;     // the conv2d or linear node
  ir::Trace x;           // the neuron's input: the graph input
  ir::Trace events;      // the layer's input: counts (conv) or spikes over T steps (linear)
  double dense_macs = 0;  // per execution of the layer
};

// A conv2d fed by a multispike (D = 4, norm 4) whose counts n are Binomial(4, rate), fixed
// timing: an SVE layer, which runs once per chunk.
SynapticLayer conv_layer(const ConvShape& shape, double rate);
// A linear fed by a LIF whose spikes are Bernoulli(rate) at each of T = 4 steps: an SIE layer.
SynapticLayer linear_layer(const LinearShape& shape, double rate);

// libero's sve.main.downsample2.encode_conv: 64 -> 128 channels, 3x3 stride 2 on 56x56.
ConvShape libero_downsample2();
// libero's sve.main.ConvBlock1_2.0.Conv.dwconv: depthwise 7x7 over 128 channels of 56x56.
ConvShape libero_dwconv1_2();
// libero's sie.layer.0.intermediate.dense: 21 tokens, 768 -> 3072.
LinearShape libero_sie_intermediate();

}  // namespace bench
