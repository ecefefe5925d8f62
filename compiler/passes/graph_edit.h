// Graph edits passes share: redirecting readers of a value, counting uses, and removing nodes
// together with the values they leave orphaned (docs/ir.md: every value has one producer).
#pragma once

#include <vector>

#include "ir/graph.h"

namespace passes {

// Every node input and graph output that reads `from` reads `to` instead.
void replace_uses(ir::Graph& graph, ir::ValueId from, ir::ValueId to);

// For every value, how many node inputs and graph outputs read it.
std::vector<int> use_counts(const ir::Graph& graph);

// A copy of `graph` with only the nodes whose flag in `keep_node` is set (one flag per node),
// the values they produce (renumbered, order kept) and all parameters. Throws ir::Error naming
// the value when a kept node or a graph output reads a value of a removed node.
ir::Graph without_nodes(const ir::Graph& graph, const std::vector<bool>& keep_node);
// The same, taking the parameters over from `graph` instead of copying them (a pass rewriting
// its own graph: no second copy of the weights is ever alive).
ir::Graph without_nodes(ir::Graph&& graph, const std::vector<bool>& keep_node);

// The nodes whose flag in `keep_node` is set, with `outputs` as the graph's outputs and only the
// parameters those nodes reference (copied): a part of `graph` to run on its own. The same
// errors as without_nodes.
ir::Graph subgraph(const ir::Graph& graph, const std::vector<bool>& keep_node,
                   const std::vector<ir::ValueId>& outputs);

}  // namespace passes
