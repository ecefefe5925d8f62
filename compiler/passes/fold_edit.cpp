#include "compiler/passes/fold_edit.h"

#include <algorithm>
#include <map>
#include <set>
#include <utility>

#include "ir/error.h"

namespace passes {

std::vector<std::vector<int32_t>> readers_of(const ir::Graph& graph) {
  std::vector<std::vector<int32_t>> readers(graph.values.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    for (ir::ValueId in : graph.nodes[i].inputs) {
      auto& list = readers.at(static_cast<size_t>(in));
      if (list.empty() || list.back() != static_cast<int32_t>(i))
        list.push_back(static_cast<int32_t>(i));
    }
  return readers;
}

bool single_reader(const ir::Graph& graph, const std::vector<std::vector<int32_t>>& readers,
                   ir::ValueId value) {
  if (std::find(graph.outputs.begin(), graph.outputs.end(), value) != graph.outputs.end())
    return false;
  const auto& list = readers.at(static_cast<size_t>(value));
  if (list.size() != 1) return false;
  const ir::Node& reader = graph.nodes.at(static_cast<size_t>(list[0]));
  return std::count(reader.inputs.begin(), reader.inputs.end(), value) == 1;
}

void adopt_output(ir::Graph& graph, int32_t producer, ir::ValueId taken) {
  ir::Node& node = graph.nodes.at(static_cast<size_t>(producer));
  const ir::ValueId old = node.outputs.at(0);
  node.outputs = {taken};
  graph.value(taken).producer_node = producer;
  graph.value(old).producer_node = -1;
}

namespace {

std::map<std::string, std::set<std::pair<int32_t, std::string>>> references(
    const ir::Graph& graph) {
  std::map<std::string, std::set<std::pair<int32_t, std::string>>> refs;
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    for (const auto& [role, key] : graph.nodes[i].params)
      refs[key].insert({static_cast<int32_t>(i), role});
  return refs;
}

}  // namespace

void apply_param_writes(ir::Graph& graph, std::vector<ParamWrite> writes,
                        const std::string& suffix) {
  // Who referenced what before any write: a key is replaced in place only when all of its
  // readers get the new contents.
  const auto refs = references(graph);
  // Equal writes to one key (the two SVE views share their weights, so their folds agree) become
  // one write for all their nodes.
  std::vector<ParamWrite> merged;
  for (ParamWrite& w : writes) {
    auto same = std::find_if(merged.begin(), merged.end(), [&w](const ParamWrite& m) {
      return m.base_key == w.base_key && m.role == w.role && m.value.shape == w.value.shape &&
             m.value.dtype == w.value.dtype && m.value.data == w.value.data;
    });
    if (same == merged.end())
      merged.push_back(std::move(w));
    else
      same->nodes.insert(same->nodes.end(), w.nodes.begin(), w.nodes.end());
  }
  std::set<std::string> written;
  for (ParamWrite& w : merged) {
    std::set<std::pair<int32_t, std::string>> targets;
    for (int32_t n : w.nodes) targets.insert({n, w.role});
    auto it = refs.find(w.base_key);
    const bool in_place = !written.count(w.base_key) &&
                          (it == refs.end() ? !graph.params.count(w.base_key)
                                            : it->second == targets);
    std::string key = w.base_key;
    if (!in_place) {
      key = w.base_key + suffix;
      for (int k = 2; graph.params.count(key) || refs.count(key); ++k)
        key = w.base_key + suffix + std::to_string(k);
    }
    graph.params[key] = std::move(w.value);
    written.insert(key);
    for (int32_t n : w.nodes) graph.nodes.at(static_cast<size_t>(n)).params[w.role] = key;
  }
}

void prune_unused_params(ir::Graph& graph) {
  std::set<std::string> read;
  for (const ir::Node& node : graph.nodes)
    for (const auto& [role, key] : node.params) read.insert(key);
  for (auto it = graph.params.begin(); it != graph.params.end();)
    it = read.count(it->first) ? std::next(it) : graph.params.erase(it);
}

std::string bias_key_for(const std::string& weight_key) {
  const std::string tail = ".weight";
  if (weight_key.size() > tail.size() &&
      weight_key.compare(weight_key.size() - tail.size(), tail.size(), tail) == 0)
    return weight_key.substr(0, weight_key.size() - tail.size()) + ".bias";
  return weight_key + ".bias";
}

ir::Tensor folded_tensor(ir::Shape shape, std::vector<double> data) {
  ir::Tensor t;
  t.shape = std::move(shape);
  t.dtype = ir::DType::f64;
  t.data = std::move(data);
  if (static_cast<int64_t>(t.data.size()) != t.numel())
    throw ir::Error("folded tensor has " + std::to_string(t.data.size()) +
                    " elements for the shape " + ir::shape_string(t.shape));
  return t;
}

std::vector<double> param_or_zeros(const ir::Graph& graph, const ir::Node& node,
                                   const std::string& role, int64_t fallback_size) {
  auto it = node.params.find(role);
  if (it == node.params.end()) return std::vector<double>(static_cast<size_t>(fallback_size), 0.0);
  return graph.param(it->second).data;
}

}  // namespace passes
