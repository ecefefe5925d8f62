#include "compiler/passes/const_fold.h"

#include <set>
#include <string>
#include <vector>

#include "compiler/passes/graph_edit.h"
#include "ir/shape_inference.h"

namespace passes {
namespace {

// Whether each node's output depends on no graph input (nodes are in topological order).
std::vector<bool> input_independent(const ir::Graph& graph) {
  std::vector<bool> value_free(graph.values.size(), false);
  std::vector<bool> node_free(graph.nodes.size(), false);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& node = graph.nodes[i];
    bool free = node.op != ir::Op::input;
    for (ir::ValueId in : node.inputs) free = free && value_free.at(static_cast<size_t>(in));
    node_free[i] = free;
    for (ir::ValueId o : node.outputs) value_free.at(static_cast<size_t>(o)) = free;
  }
  return node_free;
}

std::string unused_key(const ir::Graph& graph, const std::string& base) {
  std::string key = base;
  for (int i = 2; graph.params.count(key); ++i) key = base + "." + std::to_string(i);
  return key;
}

}  // namespace

ir::Graph const_fold(ir::Graph graph, ir::Precision precision) {
  const std::vector<bool> free = input_independent(graph);
  std::vector<bool> read_by_dependent(graph.values.size(), false);
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    if (!free[i])
      for (ir::ValueId in : graph.nodes[i].inputs)
        read_by_dependent.at(static_cast<size_t>(in)) = true;
  for (ir::ValueId o : graph.outputs) read_by_dependent.at(static_cast<size_t>(o)) = true;

  std::vector<ir::ValueId> boundary;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& node = graph.nodes[i];
    if (free[i] && node.op != ir::Op::constant &&
        read_by_dependent.at(static_cast<size_t>(node.outputs.at(0))))
      boundary.push_back(node.outputs[0]);
  }
  if (boundary.empty()) return graph;

  // The input-independent part alone, with the boundary as its outputs, needs no inputs (and
  // only the parameters its nodes read).
  const ir::Graph independent = subgraph(graph, free, boundary);
  ir::RunOptions options;
  options.precision = precision;
  const ir::RunResult result = ir::run(independent, {}, options);

  std::set<std::string> dropped_keys;  // parameters of folded and removed nodes
  for (ir::ValueId id : boundary) {
    const ir::Value& v = graph.value(id);
    const ir::Trace& trace = result.values.at(v.name);
    ir::Tensor tensor;
    tensor.dtype = ir::DType::f64;
    tensor.shape = v.shape;
    if (v.timing == ir::Timing::timed) tensor.shape.insert(tensor.shape.begin(), graph.timesteps);
    for (const auto& step : trace.steps)
      tensor.data.insert(tensor.data.end(), step.begin(), step.end());
    const std::string key = unused_key(graph, v.name + ".folded");
    graph.params.emplace(key, std::move(tensor));
    ir::Node& node = graph.nodes.at(static_cast<size_t>(v.producer_node));
    for (const auto& [role, old_key] : node.params) dropped_keys.insert(old_key);
    node.op = ir::Op::constant;
    node.inputs.clear();
    node.params = {{"value", key}};
    node.attrs = ir::Attrs();
    if (v.domain != ir::Domain::real)
      node.attrs.set("domain", std::string(ir::domain_name(v.domain)));
    if (v.domain == ir::Domain::count) node.attrs.set("unit", v.unit);
    if (v.timing == ir::Timing::timed) node.attrs.set("timed", true);
  }

  // Drop the input-independent nodes nothing reads any more, and the parameters only they (or
  // the folded nodes, before they became constants) read.
  std::vector<bool> keep(graph.nodes.size(), true);
  std::vector<bool> read(graph.values.size(), false);
  for (ir::ValueId o : graph.outputs) read.at(static_cast<size_t>(o)) = true;
  for (size_t i = graph.nodes.size(); i-- > 0;) {
    const ir::Node& node = graph.nodes[i];
    keep[i] = !free[i] || read.at(static_cast<size_t>(node.outputs.at(0)));
    if (keep[i])
      for (ir::ValueId in : node.inputs) read.at(static_cast<size_t>(in)) = true;
  }
  std::set<std::string> kept_keys;
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    for (const auto& [role, key] : graph.nodes[i].params)
      (keep[i] ? kept_keys : dropped_keys).insert(key);
  ir::Graph out = without_nodes(std::move(graph), keep);
  for (const std::string& key : dropped_keys)
    if (!kept_keys.count(key)) out.params.erase(key);
  return out;
}

ir::Graph const_fold(ir::Graph graph) { return const_fold(std::move(graph), ir::Precision::f64); }

}  // namespace passes
