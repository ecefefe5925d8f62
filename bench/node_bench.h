// Runs one node of a graph through ir::kernels::run_kernel, as the interpreter does, on given
// input traces: the fixed-point interpreter's path for a node with `fixed_point`.
#pragma once

#include <cstdint>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace bench {

// Node `index` of `graph` on `inputs` (one per node input) in float64; returns its stats. The
// output is timed when any input is or the node is a LIF (docs/ir.md, timing rule).
ir::NodeStats run_node_once(const ir::Graph& graph, int32_t index,
                            const std::vector<const ir::Trace*>& inputs, ir::Trace& output);

}  // namespace bench
