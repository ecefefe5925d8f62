// Emits IR nodes for model builders: one call per layer, weights taken from a ParamSource under
// their checkpoint keys, values named by module path.
#pragma once

#include <optional>
#include <string>

#include "compiler/frontend/model_config.h"
#include "compiler/frontend/param_source.h"
#include "ir/graph.h"

namespace frontend {

struct Conv2dSpec {
  int64_t in_channels = 0, out_channels = 0, kernel = 1, stride = 1, padding = 0, groups = 1;
  bool bias = false;
};

class GraphBuilder {
 public:
  GraphBuilder(ir::Graph& graph, ParamSource& params) : graph_(graph), params_(params) {}

  // The module later nodes belong to in reports ("sve", "sie", "projections", "mwsf", ...).
  void set_module(std::string module) { module_ = std::move(module); }

  ir::ValueId input(const std::string& name, ir::Shape shape, ir::Domain domain);
  // A parameter as a fixed value (`domain` real unless given).
  ir::ValueId constant(const std::string& key, const ir::Shape& shape, ParamRole role,
                       const std::string& name);
  // A builder-made constant that is no checkpoint tensor (e.g. a mask of ones).
  ir::ValueId literal(const std::string& name, ir::Tensor value, ir::Domain domain);

  // `key` is the checkpoint prefix ("sve.downsample1_1.encode_conv"): weight = key + ".weight".
  // `weight_shape` is how the checkpoint stores the weight when it is not [Co, Ci/g, k, k] (a
  // 1x1 Conv1d's [Co, Ci, 1]); it is kept as [Co, Ci/g, k, k].
  ir::ValueId conv2d(ir::ValueId x, const std::string& key, const Conv2dSpec& spec,
                     const std::string& name, std::optional<ir::Shape> weight_shape = {});
  // y = x W^T + b; `weight_shape` is how the checkpoint stores W (a Conv1d's [out, in, 1] is
  // taken as is and kept as [out, in]).
  ir::ValueId linear(ir::ValueId x, const std::string& key, int64_t in, int64_t out, bool bias,
                     const std::string& name, std::optional<ir::Shape> weight_shape = {});
  ir::ValueId batchnorm(ir::ValueId x, const std::string& key, int64_t channels, int64_t axis,
                        double eps, const std::string& name, bool residual_branch_end = false);
  // (x - mean[c]) / std[c] along `axis`.
  ir::ValueId normalize(ir::ValueId x, int64_t axis, std::vector<double> mean,
                        std::vector<double> std, const std::string& name);
  ir::ValueId layernorm(ir::ValueId x, const std::string& key, int64_t n, double eps,
                        const std::string& name);
  ir::ValueId rmsnorm(ir::ValueId x, const std::string& weight_key, int64_t n, double eps,
                      const std::string& name);
  ir::ValueId embedding(ir::ValueId ids, const std::string& weight_key, int64_t rows,
                        int64_t dim, const std::string& name);
  // x . H (or x . H^T); `key` the matrix ([n, n] or [B, n/B, n/B]); `msign` in training form.
  ir::ValueId orthogonal(ir::ValueId x, const std::string& key, const ir::Shape& shape,
                         bool transpose, bool msign, const std::string& name);
  ir::ValueId lif(ir::ValueId x, const NeuronConfig& neuron, const std::string& name);
  // n = round_half_even(clamp(x, 0, D)), emitted as n / norm (norm = D unless given).
  ir::ValueId multispike(ir::ValueId x, int64_t D, const std::string& name,
                         std::optional<double> norm = {});
  ir::ValueId add(ir::ValueId a, ir::ValueId b, const std::string& name);
  ir::ValueId scale(ir::ValueId x, double factor, const std::string& name);
  ir::ValueId channel_scale(ir::ValueId x, const std::string& key, int64_t n, ParamRole role,
                            const std::string& name);
  ir::ValueId concat(const std::vector<ir::ValueId>& xs, int64_t axis, const std::string& name);
  ir::ValueId slice(ir::ValueId x, int64_t axis, int64_t start, int64_t length,
                    const std::string& name);
  ir::ValueId reshape(ir::ValueId x, ir::Shape shape, const std::string& name);
  ir::ValueId transpose(ir::ValueId x, std::vector<int64_t> perm, const std::string& name);
  ir::ValueId qk_matmul(ir::ValueId q, ir::ValueId k, int64_t heads, const std::string& name);
  ir::ValueId sv_matmul(ir::ValueId s, ir::ValueId v, int64_t heads, double factor,
                        const std::string& name);
  ir::ValueId key_mask(ir::ValueId r, ir::ValueId mask, const std::string& name);
  ir::ValueId wta_topk(ir::ValueId r, std::optional<ir::ValueId> mask, int64_t k,
                       const std::string& name);
  ir::ValueId mean_t(ir::ValueId x, const std::string& name);
  ir::ValueId mean_axis(ir::ValueId x, int64_t axis, const std::string& name);
  ir::ValueId tanh(ir::ValueId x, const std::string& name);

  const ir::Graph& graph() const { return graph_; }
  const ir::Shape& shape(ir::ValueId v) const { return graph_.value(v).shape; }

 private:
  // Takes `key` from the source once (two SVE views share their weights) and returns it.
  const std::string& param(const std::string& key, const ir::Shape& shape, ParamRole role,
                           std::optional<ir::Shape> stored_shape = {});
  ir::ValueId emit(ir::Op op, std::vector<ir::ValueId> inputs, ir::Attrs attrs,
                   std::map<std::string, std::string> params, const std::string& name);

  ir::Graph& graph_;
  ParamSource& params_;
  std::string module_;
};

}  // namespace frontend
