// What every pass test checks: the float64 interpreter gives the same spikes in every neuron
// layer and the same real outputs (1e-9 relative) before and after the pass, on tiny synthetic
// checkpoints.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace pass_testing {

// The tiny VLA with a fused-SIE synthetic checkpoint of `seed` (built once per seed).
const ir::Graph& tiny_graph(uint64_t seed);
// Two calibration observations of tiny for `seed`, restricted to `graph`'s inputs.
std::vector<ir::Inputs> tiny_inputs(const ir::Graph& graph, uint64_t seed);

struct Comparison {
  int neuron_layers_compared = 0;
  std::vector<std::string> neuron_layers_missing;  // neuron outputs of `before` absent after
};

// Runs both graphs in float64 on every observation and adds a gtest failure for any neuron
// layer (lif, multispike) of `before` whose events (spikes, or counts n = value / unit) differ
// from the value of the same name in `after`, and for any graph output differing by more than
// 1e-9 relative. Values of `before` whose name `after` lacks are listed, not compared; a value
// named in `merged` (before name -> after name) is compared against its survivor.
Comparison expect_same_behaviour(const ir::Graph& before, const ir::Graph& after,
                                 const std::vector<ir::Inputs>& inputs,
                                 const std::vector<std::pair<std::string, std::string>>& merged =
                                     {});

int count_ops(const ir::Graph& graph, ir::Op op);

}  // namespace pass_testing
