#include "compiler/passes/fold_input_norm.h"

#include <string>
#include <vector>

#include "compiler/passes/fold_edit.h"
#include "compiler/passes/graph_edit.h"

namespace passes {

ir::Graph fold_input_norm(ir::Graph graph) {
  const auto readers = readers_of(graph);
  std::vector<ParamWrite> writes;
  std::vector<bool> keep(graph.nodes.size(), true);
  std::vector<std::pair<int32_t, std::vector<double>>> pads;  // conv -> its new pad_value
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const ir::Node& norm = graph.nodes[i];
    if (norm.op != ir::Op::normalize) continue;
    const ir::ValueId y = norm.outputs[0];
    const ir::Shape& shape = graph.value(y).shape;
    const int64_t axis = norm.attrs.get_int("axis");
    if (shape.size() != 3 || !(axis == 0 || axis == -3) || !single_reader(graph, readers, y))
      continue;
    const int32_t c = readers[static_cast<size_t>(y)][0];
    const ir::Node& conv = graph.nodes[static_cast<size_t>(c)];
    if (conv.op != ir::Op::conv2d || conv.inputs.at(0) != y) continue;

    const std::vector<double>& mean = norm.attrs.get_floats("mean");
    const std::vector<double>& std_dev = norm.attrs.get_floats("std");
    const std::string& w_key = conv.params.at("weight");
    const ir::Tensor& w = graph.param(w_key);
    const int64_t out = w.shape[0], cig = w.shape[1], taps = w.shape[2] * w.shape[3];
    const int64_t groups = conv.attrs.get_int("groups", 1), per_group = out / groups;
    std::vector<double> weight = w.data;
    std::vector<double> bias = param_or_zeros(graph, conv, "bias", out);
    for (int64_t o = 0; o < out; ++o) {
      double shift = 0.0;
      for (int64_t k = 0; k < cig; ++k) {
        const auto ch = static_cast<size_t>((o / per_group) * cig + k);
        for (int64_t t = 0; t < taps; ++t) {
          double& wv = weight[static_cast<size_t>((o * cig + k) * taps + t)];
          shift += wv * mean[ch] / std_dev[ch];
          wv /= std_dev[ch];
        }
      }
      bias[static_cast<size_t>(o)] -= shift;
    }
    std::vector<double> pad(mean.size(), 0.0);
    if (conv.attrs.has("pad_value")) pad = conv.attrs.get_floats("pad_value");
    for (size_t ch = 0; ch < pad.size(); ++ch) pad[ch] = pad[ch] * std_dev[ch] + mean[ch];
    const std::string b_key =
        conv.params.count("bias") ? conv.params.at("bias") : bias_key_for(w_key);
    writes.push_back({{c}, "weight", w_key, folded_tensor(w.shape, std::move(weight))});
    writes.push_back({{c}, "bias", b_key, folded_tensor({out}, std::move(bias))});
    pads.push_back({c, std::move(pad)});
    keep[i] = false;
  }
  for (auto& [c, pad] : pads) {
    ir::Node& conv = graph.nodes[static_cast<size_t>(c)];
    conv.inputs[0] = graph.nodes[static_cast<size_t>(graph.value(conv.inputs[0]).producer_node)].inputs[0];
    conv.attrs.set("pad_value", std::move(pad));
  }
  apply_param_writes(graph, std::move(writes), ".fold_input_norm");
  graph = without_nodes(std::move(graph), keep);
  prune_unused_params(graph);
  return graph;
}

}  // namespace passes
