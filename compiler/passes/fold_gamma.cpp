#include "compiler/passes/fold_gamma.h"

#include <string>
#include <vector>

#include "compiler/passes/fold_edit.h"
#include "compiler/passes/graph_edit.h"

namespace passes {
namespace {

// Whether node `producer` can absorb a per-channel scale of its output's last axis.
bool absorbs_scale(const ir::Graph& graph, const ir::Node& producer) {
  if (producer.op == ir::Op::linear) return true;
  if (producer.op != ir::Op::batchnorm) return false;
  const auto rank = static_cast<int64_t>(graph.value(producer.outputs[0]).shape.size());
  const int64_t axis = producer.attrs.get_int("axis");
  return axis == -1 || axis == rank - 1;
}

}  // namespace

ir::Graph fold_gamma(ir::Graph graph) {
  const auto readers = readers_of(graph);
  std::vector<ParamWrite> writes;
  std::vector<bool> keep(graph.nodes.size(), true);
  std::vector<std::pair<int32_t, ir::ValueId>> adoptions;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& scale = graph.nodes[i];
    if (scale.op != ir::Op::scale || !scale.params.count("scale")) continue;
    const ir::ValueId x = scale.inputs.at(0);
    const int32_t p = graph.value(x).producer_node;
    if (p < 0 || !single_reader(graph, readers, x)) continue;
    const ir::Node& producer = graph.nodes[static_cast<size_t>(p)];
    if (!absorbs_scale(graph, producer)) continue;
    const double factor = scale.attrs.get_float("factor", 1.0);
    const std::vector<double>& g = graph.param(scale.params.at("scale")).data;
    const auto channels = static_cast<int64_t>(g.size());
    auto scaled = [&](const std::string& role) {
      const ir::Tensor& t = graph.param(producer.params.at(role));
      std::vector<double> data = t.data;
      const int64_t row = t.numel() / channels;  // a weight [out, in] scales whole rows
      for (int64_t o = 0; o < channels; ++o)
        for (int64_t k = 0; k < row; ++k)
          data[static_cast<size_t>(o * row + k)] *= factor * g[static_cast<size_t>(o)];
      return ParamWrite{{p}, role, producer.params.at(role), folded_tensor(t.shape, data)};
    };
    writes.push_back(scaled("weight"));  // a linear's W rows, or a batchnorm's weight
    if (producer.params.count("bias")) writes.push_back(scaled("bias"));
    adoptions.push_back({p, scale.outputs[0]});
    keep[i] = false;
  }
  for (const auto& [producer, value] : adoptions) adopt_output(graph, producer, value);
  apply_param_writes(graph, std::move(writes), ".fold_gamma");
  graph = without_nodes(std::move(graph), keep);
  prune_unused_params(graph);
  return graph;
}

}  // namespace passes
