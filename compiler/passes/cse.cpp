#include "compiler/passes/cse.h"

#include <map>
#include <set>
#include <tuple>
#include <vector>

#include "compiler/passes/graph_edit.h"

namespace passes {
namespace {

// What decides a node's result: equal keys compute equal values (every op is deterministic).
using NodeKey = std::tuple<ir::Op, std::vector<ir::ValueId>, std::map<std::string, ir::AttrValue>,
                           std::map<std::string, std::string>>;

}  // namespace

ir::Graph cse(ir::Graph graph) {
  const std::set<ir::ValueId> outputs(graph.outputs.begin(), graph.outputs.end());
  std::map<NodeKey, ir::ValueId> first;
  std::vector<bool> keep(graph.nodes.size(), true);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& node = graph.nodes[i];
    if (node.op == ir::Op::input || node.outputs.size() != 1) continue;
    const ir::ValueId out = node.outputs[0];
    NodeKey key{node.op, node.inputs, node.attrs.all(), node.params};
    auto [it, inserted] = first.emplace(std::move(key), out);
    if (inserted || outputs.count(out)) continue;
    // Later nodes' inputs are rewritten before they are keyed, so duplicates chain.
    replace_uses(graph, out, it->second);
    keep[i] = false;
  }
  return without_nodes(std::move(graph), keep);
}

}  // namespace passes
