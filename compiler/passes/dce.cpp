#include "compiler/passes/dce.h"

#include <set>
#include <string>
#include <vector>

#include "compiler/passes/graph_edit.h"

namespace passes {

ir::Graph dce(ir::Graph graph) {
  std::vector<bool> live_value(graph.values.size(), false);
  for (ir::ValueId o : graph.outputs) live_value.at(static_cast<size_t>(o)) = true;
  std::vector<bool> keep(graph.nodes.size(), false);
  // Nodes are in topological order, so one backward sweep finds everything the outputs read.
  for (size_t i = graph.nodes.size(); i-- > 0;) {
    const ir::Node& node = graph.nodes[i];
    bool live = node.op == ir::Op::input;
    for (ir::ValueId o : node.outputs) live = live || live_value.at(static_cast<size_t>(o));
    if (!live) continue;
    keep[i] = true;
    for (ir::ValueId in : node.inputs) live_value.at(static_cast<size_t>(in)) = true;
  }
  ir::Graph out = without_nodes(std::move(graph), keep);
  std::set<std::string> read;
  for (const ir::Node& node : out.nodes)
    for (const auto& [role, key] : node.params) read.insert(key);
  for (auto it = out.params.begin(); it != out.params.end();)
    it = read.count(it->first) ? std::next(it) : out.params.erase(it);
  return out;
}

}  // namespace passes
