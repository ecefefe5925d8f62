#include "compiler/passes/graph_edit.h"

#include <string>

#include "ir/error.h"

namespace passes {

void replace_uses(ir::Graph& graph, ir::ValueId from, ir::ValueId to) {
  for (ir::Node& node : graph.nodes)
    for (ir::ValueId& in : node.inputs)
      if (in == from) in = to;
  for (ir::ValueId& out : graph.outputs)
    if (out == from) out = to;
}

std::vector<int> use_counts(const ir::Graph& graph) {
  std::vector<int> uses(graph.values.size(), 0);
  for (const ir::Node& node : graph.nodes)
    for (ir::ValueId in : node.inputs) ++uses.at(static_cast<size_t>(in));
  for (ir::ValueId out : graph.outputs) ++uses.at(static_cast<size_t>(out));
  return uses;
}

namespace {

// The kept nodes and their values of `graph`, renumbered, with `outputs` mapped; no parameters.
ir::Graph kept_structure(const ir::Graph& graph, const std::vector<bool>& keep_node,
                         const std::vector<ir::ValueId>& outputs) {
  if (keep_node.size() != graph.nodes.size())
    throw ir::Error("without_nodes: " + std::to_string(keep_node.size()) + " flags for " +
                    std::to_string(graph.nodes.size()) + " nodes; give one flag per node");
  ir::Graph out;
  out.model = graph.model;
  out.timesteps = graph.timesteps;
  std::vector<ir::ValueId> renumbered(graph.values.size(), -1);
  for (size_t i = 0; i < graph.values.size(); ++i) {
    const ir::Value& v = graph.values[i];
    const bool kept = v.producer_node >= 0 && keep_node.at(static_cast<size_t>(v.producer_node));
    if (!kept) continue;
    ir::Value copy = v;
    copy.producer_node = -1;
    renumbered[i] = static_cast<ir::ValueId>(out.values.size());
    out.values.push_back(std::move(copy));
  }
  auto map = [&](ir::ValueId id, const std::string& reader) {
    const ir::ValueId mapped = renumbered.at(static_cast<size_t>(id));
    if (mapped < 0)
      throw ir::Error("value '" + graph.value(id).name + "' is removed but " + reader +
                      " still reads it; keep its producer or redirect the reader first");
    return mapped;
  };
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    if (!keep_node[i]) continue;
    ir::Node node = graph.nodes[i];
    for (ir::ValueId& in : node.inputs) in = map(in, "node '" + node.name + "'");
    for (ir::ValueId& o : node.outputs) o = map(o, "node '" + node.name + "'");
    out.add_node(std::move(node));  // also lists input nodes' outputs as graph inputs
  }
  for (ir::ValueId o : outputs) out.outputs.push_back(map(o, "the graph's outputs"));
  return out;
}

}  // namespace

ir::Graph without_nodes(const ir::Graph& graph, const std::vector<bool>& keep_node) {
  ir::Graph out = kept_structure(graph, keep_node, graph.outputs);
  out.params = graph.params;
  return out;
}

ir::Graph without_nodes(ir::Graph&& graph, const std::vector<bool>& keep_node) {
  ir::Graph out = kept_structure(graph, keep_node, graph.outputs);
  out.params = std::move(graph.params);
  return out;
}

ir::Graph subgraph(const ir::Graph& graph, const std::vector<bool>& keep_node,
                   const std::vector<ir::ValueId>& outputs) {
  ir::Graph out = kept_structure(graph, keep_node, outputs);
  for (const ir::Node& node : out.nodes)
    for (const auto& [role, key] : node.params) {
      auto it = graph.params.find(key);
      if (it != graph.params.end()) out.params.emplace(key, it->second);
    }
  return out;
}

}  // namespace passes
