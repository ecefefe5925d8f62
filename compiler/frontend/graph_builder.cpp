#include "compiler/frontend/graph_builder.h"

#include "ir/error.h"
#include "ir/shape_inference.h"

namespace frontend {

using ir::Attrs;
using ir::Op;
using ir::ValueId;

const std::string& GraphBuilder::param(const std::string& key, const ir::Shape& shape,
                                       ParamRole role, std::optional<ir::Shape> stored_shape) {
  auto it = graph_.params.find(key);
  if (it == graph_.params.end()) {
    ir::Tensor t = params_.take(key, shape, role);
    if (stored_shape) t.shape = *stored_shape;
    it = graph_.params.emplace(key, std::move(t)).first;
  }
  return it->first;
}

ValueId GraphBuilder::emit(Op op, std::vector<ValueId> inputs, Attrs attrs,
                           std::map<std::string, std::string> params, const std::string& name) {
  ir::Node node;
  node.op = op;
  node.name = name;
  node.inputs = std::move(inputs);
  node.attrs = std::move(attrs);
  node.params = std::move(params);
  node.module = module_;
  return ir::add_op(graph_, std::move(node), name);
}

ValueId GraphBuilder::input(const std::string& name, ir::Shape shape, ir::Domain domain) {
  const ValueId id = ir::add_input(graph_, name, std::move(shape), domain, ir::Timing::fixed);
  graph_.nodes.back().module = "input";
  return id;
}

ValueId GraphBuilder::constant(const std::string& key, const ir::Shape& shape, ParamRole role,
                               const std::string& name) {
  return emit(Op::constant, {}, {}, {{"value", param(key, shape, role)}}, name);
}

ValueId GraphBuilder::literal(const std::string& name, ir::Tensor value, ir::Domain domain) {
  const std::string key = "const." + name;
  graph_.params[key] = std::move(value);
  Attrs attrs;
  attrs.set("domain", std::string(ir::domain_name(domain)));
  return emit(Op::constant, {}, std::move(attrs), {{"value", key}}, name);
}

ValueId GraphBuilder::conv2d(ValueId x, const std::string& key, const Conv2dSpec& s,
                             const std::string& name, std::optional<ir::Shape> weight_shape) {
  Attrs attrs;
  attrs.set("stride", s.stride);
  attrs.set("padding", s.padding);
  attrs.set("groups", s.groups);
  const ir::Shape dense{s.out_channels, s.in_channels / s.groups, s.kernel, s.kernel};
  std::map<std::string, std::string> p{
      {"weight", param(key + ".weight", weight_shape.value_or(dense), ParamRole::conv_weight,
                       weight_shape ? std::optional<ir::Shape>(dense) : std::nullopt)}};
  if (s.bias) p["bias"] = param(key + ".bias", {s.out_channels}, ParamRole::bias);
  return emit(Op::conv2d, {x}, std::move(attrs), std::move(p), name);
}

ValueId GraphBuilder::linear(ValueId x, const std::string& key, int64_t in, int64_t out,
                             bool bias, const std::string& name,
                             std::optional<ir::Shape> weight_shape) {
  const ir::Shape dense{out, in};
  std::map<std::string, std::string> p{
      {"weight", param(key + ".weight", weight_shape.value_or(dense), ParamRole::linear_weight,
                       weight_shape ? std::optional<ir::Shape>(dense) : std::nullopt)}};
  if (bias) p["bias"] = param(key + ".bias", {out}, ParamRole::bias);
  return emit(Op::linear, {x}, {}, std::move(p), name);
}

ValueId GraphBuilder::batchnorm(ValueId x, const std::string& key, int64_t channels, int64_t axis,
                                double eps, const std::string& name, bool residual_branch_end) {
  Attrs attrs;
  attrs.set("axis", axis);
  attrs.set("eps", eps);
  const ir::Shape c{channels};
  std::map<std::string, std::string> p{
      {"weight", param(key + ".weight", c,
                       residual_branch_end ? ParamRole::bn_residual_weight : ParamRole::bn_weight)},
      {"bias", param(key + ".bias", c, ParamRole::bn_bias)},
      {"running_mean", param(key + ".running_mean", c, ParamRole::bn_mean)},
      {"running_var", param(key + ".running_var", c, ParamRole::bn_var)}};
  return emit(Op::batchnorm, {x}, std::move(attrs), std::move(p), name);
}

ValueId GraphBuilder::normalize(ValueId x, int64_t axis, std::vector<double> mean,
                                std::vector<double> std, const std::string& name) {
  Attrs attrs;
  attrs.set("axis", axis);
  attrs.set("mean", std::move(mean));
  attrs.set("std", std::move(std));
  return emit(Op::normalize, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::layernorm(ValueId x, const std::string& key, int64_t n, double eps,
                                const std::string& name) {
  Attrs attrs;
  attrs.set("eps", eps);
  return emit(Op::layernorm, {x}, std::move(attrs),
              {{"weight", param(key + ".weight", {n}, ParamRole::norm_weight)},
               {"bias", param(key + ".bias", {n}, ParamRole::norm_bias)}},
              name);
}

ValueId GraphBuilder::rmsnorm(ValueId x, const std::string& weight_key, int64_t n, double eps,
                              const std::string& name) {
  Attrs attrs;
  attrs.set("eps", eps);
  return emit(Op::rmsnorm, {x}, std::move(attrs),
              {{"weight", param(weight_key, {n}, ParamRole::norm_weight)}}, name);
}

ValueId GraphBuilder::embedding(ValueId ids, const std::string& weight_key, int64_t rows,
                                int64_t dim, const std::string& name) {
  return emit(Op::embedding, {ids}, {},
              {{"weight", param(weight_key, {rows, dim}, ParamRole::embedding)}}, name);
}

ValueId GraphBuilder::orthogonal(ValueId x, const std::string& key, const ir::Shape& shape,
                                 bool transpose, bool msign, const std::string& name) {
  Attrs attrs;
  attrs.set("transpose", transpose);
  attrs.set("msign", msign);
  return emit(Op::orthogonal, {x}, std::move(attrs),
              {{"matrix", param(key, shape, ParamRole::orthogonal)}}, name);
}

ValueId GraphBuilder::lif(ValueId x, const NeuronConfig& n, const std::string& name) {
  Attrs attrs;
  attrs.set("tau", n.tau);
  attrs.set("decay_input", n.decay_input);
  attrs.set("v_threshold", n.v_threshold);
  if (n.v_reset) attrs.set("v_reset", *n.v_reset);
  return emit(Op::lif, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::multispike(ValueId x, int64_t D, const std::string& name,
                                 std::optional<double> norm) {
  Attrs attrs;
  attrs.set("D", D);
  if (norm) attrs.set("norm", *norm);
  return emit(Op::multispike, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::add(ValueId a, ValueId b, const std::string& name) {
  return emit(Op::add, {a, b}, {}, {}, name);
}

ValueId GraphBuilder::scale(ValueId x, double factor, const std::string& name) {
  Attrs attrs;
  attrs.set("factor", factor);
  return emit(Op::scale, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::channel_scale(ValueId x, const std::string& key, int64_t n, ParamRole role,
                                    const std::string& name) {
  return emit(Op::scale, {x}, {}, {{"scale", param(key, {n}, role)}}, name);
}

ValueId GraphBuilder::concat(const std::vector<ValueId>& xs, int64_t axis,
                             const std::string& name) {
  Attrs attrs;
  attrs.set("axis", axis);
  return emit(Op::concat, xs, std::move(attrs), {}, name);
}

ValueId GraphBuilder::slice(ValueId x, int64_t axis, int64_t start, int64_t length,
                            const std::string& name) {
  Attrs attrs;
  attrs.set("axis", axis);
  attrs.set("start", start);
  attrs.set("length", length);
  return emit(Op::slice, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::reshape(ValueId x, ir::Shape shape, const std::string& name) {
  Attrs attrs;
  attrs.set("shape", std::vector<int64_t>(shape.begin(), shape.end()));
  return emit(Op::reshape, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::transpose(ValueId x, std::vector<int64_t> perm, const std::string& name) {
  Attrs attrs;
  attrs.set("perm", std::move(perm));
  return emit(Op::transpose, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::qk_matmul(ValueId q, ValueId k, int64_t heads, const std::string& name) {
  Attrs attrs;
  attrs.set("heads", heads);
  return emit(Op::qk_matmul, {q, k}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::sv_matmul(ValueId s, ValueId v, int64_t heads, double factor,
                                const std::string& name) {
  Attrs attrs;
  attrs.set("heads", heads);
  if (factor != 1.0) attrs.set("factor", factor);
  return emit(Op::sv_matmul, {s, v}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::key_mask(ValueId r, ValueId mask, const std::string& name) {
  return emit(Op::key_mask, {r, mask}, {}, {}, name);
}

ValueId GraphBuilder::wta_topk(ValueId r, std::optional<ValueId> mask, int64_t k,
                               const std::string& name) {
  Attrs attrs;
  attrs.set("k", k);
  std::vector<ValueId> inputs{r};
  if (mask) inputs.push_back(*mask);
  return emit(Op::wta_topk, std::move(inputs), std::move(attrs), {}, name);
}

ValueId GraphBuilder::mean_t(ValueId x, const std::string& name) {
  return emit(Op::mean_t, {x}, {}, {}, name);
}

ValueId GraphBuilder::mean_axis(ValueId x, int64_t axis, const std::string& name) {
  Attrs attrs;
  attrs.set("axis", axis);
  return emit(Op::mean_axis, {x}, std::move(attrs), {}, name);
}

ValueId GraphBuilder::tanh(ValueId x, const std::string& name) {
  return emit(Op::tanh, {x}, {}, {}, name);
}

}  // namespace frontend
