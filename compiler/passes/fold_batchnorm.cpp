#include "compiler/passes/fold_batchnorm.h"

#include <cmath>
#include <optional>

#include "compiler/passes/fold_edit.h"
#include "compiler/passes/graph_edit.h"
#include "ir/shape_inference.h"

namespace passes {
namespace {

// How a batchnorm folds: into node `target`, whose output unit o meets BN channel o mod channels;
// `through` is the reshape between them, if any.
struct BatchnormFold {
  int32_t batchnorm = -1, target = -1;
  std::optional<int32_t> through;
};

int64_t normalized_axis(int64_t axis, size_t rank) {
  return axis < 0 ? axis + static_cast<int64_t>(rank) : axis;
}

// The fold of batchnorm node `index`, or the reason there is none.
std::optional<BatchnormFold> fold_of(const ir::Graph& graph,
                                     const std::vector<std::vector<int32_t>>& readers,
                                     int32_t index, std::string* why) {
  const ir::Node& bn = graph.nodes[static_cast<size_t>(index)];
  const ir::ValueId x = bn.inputs.at(0);
  const ir::Shape& shape = graph.value(x).shape;
  const int64_t axis = normalized_axis(bn.attrs.get_int("axis"), shape.size());
  const int64_t channels = shape.at(static_cast<size_t>(axis));
  auto refuse = [&](const std::string& reason) -> std::optional<BatchnormFold> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const int32_t p = graph.value(x).producer_node;
  if (p < 0) return refuse("its input has no producer");
  const ir::Node& producer = graph.nodes[static_cast<size_t>(p)];
  if (!single_reader(graph, readers, x))
    return refuse("its input '" + graph.value(x).name + "' has other readers");
  if (producer.op == ir::Op::conv2d) {
    if (axis != 0) return refuse("it normalises axis " + std::to_string(axis) +
                                 " of the conv2d output, not the channel axis 0");
    return BatchnormFold{index, p, std::nullopt};
  }
  const bool last_axis = axis + 1 == static_cast<int64_t>(shape.size());
  if (!last_axis)
    return refuse("it normalises axis " + std::to_string(axis) + ", not the last axis");
  int32_t target = p;
  std::optional<int32_t> through;
  if (producer.op == ir::Op::reshape) {
    const ir::ValueId before = producer.inputs.at(0);
    const int32_t q = graph.value(before).producer_node;
    if (q < 0 || graph.nodes[static_cast<size_t>(q)].op != ir::Op::linear ||
        !single_reader(graph, readers, before))
      return refuse("its input is a reshape of something other than a linear only it reads");
    target = q;
    through = p;
  } else if (producer.op != ir::Op::linear) {
    return refuse(std::string("its input is produced by ") + ir::op_name(producer.op) + " '" +
                  producer.name + "', not by a conv2d or linear");
  }
  const int64_t units = graph.value(graph.nodes[static_cast<size_t>(target)].outputs[0]).shape.back();
  if (units % channels != 0)
    return refuse("the linear's " + std::to_string(units) + " outputs are no multiple of its " +
                  std::to_string(channels) + " channels");
  return BatchnormFold{index, target, through};
}

}  // namespace

ir::Graph fold_batchnorm(ir::Graph graph) {
  const auto readers = readers_of(graph);
  std::vector<BatchnormFold> folds;
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    if (graph.nodes[i].op == ir::Op::batchnorm)
      if (auto f = fold_of(graph, readers, static_cast<int32_t>(i), nullptr)) folds.push_back(*f);

  std::vector<ParamWrite> writes;
  for (const BatchnormFold& f : folds) {
    const ir::Node& bn = graph.nodes[static_cast<size_t>(f.batchnorm)];
    const ir::Node& target = graph.nodes[static_cast<size_t>(f.target)];
    const std::vector<double>& gamma = graph.param(bn.params.at("weight")).data;
    const std::vector<double>& beta = graph.param(bn.params.at("bias")).data;
    const std::vector<double>& mean = graph.param(bn.params.at("running_mean")).data;
    const std::vector<double>& var = graph.param(bn.params.at("running_var")).data;
    const double eps = bn.attrs.get_float("eps");
    const auto channels = static_cast<int64_t>(gamma.size());
    const std::string& w_key = target.params.at("weight");
    const ir::Tensor& w = graph.param(w_key);
    const int64_t units = w.shape.at(0), row = w.numel() / units;
    std::vector<double> weight = w.data;
    std::vector<double> bias = param_or_zeros(graph, target, "bias", units);
    for (int64_t o = 0; o < units; ++o) {
      const auto c = static_cast<size_t>(o % channels);
      const double s = gamma[c] / std::sqrt(var[c] + eps);
      for (int64_t k = 0; k < row; ++k) weight[static_cast<size_t>(o * row + k)] *= s;
      bias[static_cast<size_t>(o)] = (bias[static_cast<size_t>(o)] - mean[c]) * s + beta[c];
    }
    const std::string b_key =
        target.params.count("bias") ? target.params.at("bias") : bias_key_for(w_key);
    writes.push_back({{f.target}, "weight", w_key, folded_tensor(w.shape, std::move(weight))});
    writes.push_back({{f.target}, "bias", b_key, folded_tensor({units}, std::move(bias))});
  }

  std::vector<bool> keep(graph.nodes.size(), true);
  for (const BatchnormFold& f : folds) {
    const ir::ValueId y = graph.nodes[static_cast<size_t>(f.batchnorm)].outputs[0];
    adopt_output(graph, f.through ? *f.through : f.target, y);
    keep[static_cast<size_t>(f.batchnorm)] = false;
    if (f.through) {
      // The linear's own output now holds normalised numbers: it must not keep the name of the
      // unnormalised ones.
      ir::Value& flat = graph.value(graph.nodes[static_cast<size_t>(f.target)].outputs[0]);
      std::string name = graph.value(y).name + ".unshaped";
      for (int k = 2; graph.find_value(name) >= 0; ++k)
        name = graph.value(y).name + ".unshaped" + std::to_string(k);
      flat.name = name;
    }
  }
  apply_param_writes(graph, std::move(writes), ".fold_batchnorm");
  graph = without_nodes(std::move(graph), keep);
  prune_unused_params(graph);
  return graph;
}

std::vector<std::string> unfolded_batchnorms(const ir::Graph& graph) {
  const auto readers = readers_of(graph);
  std::vector<std::string> lines;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    if (graph.nodes[i].op != ir::Op::batchnorm) continue;
    std::string why;
    if (!fold_of(graph, readers, static_cast<int32_t>(i), &why))
      lines.push_back(ir::node_label(graph, graph.nodes[i]) + " stays: " + why);
  }
  return lines;
}

}  // namespace passes
