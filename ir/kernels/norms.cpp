#include "ir/kernels/norms.h"

#include <cmath>

#include "ir/kernels/summation.h"

namespace ir::kernels {

template <class S>
void batchnorm(const S* x, int64_t outer, int64_t channels, int64_t inner, const S* weight,
               const S* bias, const S* mean, const S* var, S eps, S* y) {
  for (int64_t c = 0; c < channels; ++c) {
    const S denom = std::sqrt(var[c] + eps);
    for (int64_t o = 0; o < outer; ++o) {
      const int64_t base = (o * channels + c) * inner;
      for (int64_t i = 0; i < inner; ++i)
        y[base + i] = (x[base + i] - mean[c]) / denom * weight[c] + bias[c];
    }
  }
}

template <class S>
void normalize(const S* x, int64_t outer, int64_t channels, int64_t inner, const S* mean,
               const S* std_dev, S* y) {
  for (int64_t o = 0; o < outer; ++o)
    for (int64_t c = 0; c < channels; ++c) {
      const int64_t base = (o * channels + c) * inner;
      for (int64_t i = 0; i < inner; ++i) y[base + i] = (x[base + i] - mean[c]) / std_dev[c];
    }
}

template <class S>
void layernorm(const S* x, int64_t rows, int64_t n, const S* weight, const S* bias, S eps,
               S* y) {
  const S count = static_cast<S>(n);
  for (int64_t r = 0; r < rows; ++r) {
    const S* row = x + r * n;
    const S mu = pairwise_sum<S>(0, n, [row](int64_t i) { return row[i]; }) / count;
    const S var = pairwise_sum<S>(0, n, [row, mu](int64_t i) {
                    const S d = row[i] - mu;
                    return d * d;
                  }) / count;
    const S denom = std::sqrt(var + eps);
    for (int64_t i = 0; i < n; ++i) y[r * n + i] = (row[i] - mu) / denom * weight[i] + bias[i];
  }
}

template <class S>
void rmsnorm(const S* x, int64_t rows, int64_t n, const S* weight, S eps, S* y) {
  const S count = static_cast<S>(n);
  for (int64_t r = 0; r < rows; ++r) {
    const S* row = x + r * n;
    const S mean_square =
        pairwise_sum<S>(0, n, [row](int64_t i) { return row[i] * row[i]; }) / count;
    const S denom = std::sqrt(mean_square + eps);
    for (int64_t i = 0; i < n; ++i) y[r * n + i] = row[i] / denom * weight[i];
  }
}

#define NEUROTILE_NORMS(S)                                                                    \
  template void batchnorm<S>(const S*, int64_t, int64_t, int64_t, const S*, const S*,         \
                             const S*, const S*, S, S*);                                      \
  template void normalize<S>(const S*, int64_t, int64_t, int64_t, const S*, const S*, S*);    \
  template void layernorm<S>(const S*, int64_t, int64_t, const S*, const S*, S, S*);          \
  template void rmsnorm<S>(const S*, int64_t, int64_t, const S*, S, S*);
NEUROTILE_NORMS(float)
NEUROTILE_NORMS(double)
#undef NEUROTILE_NORMS

namespace {

const Tensor& channel_param(const NodeRun& run, const std::string& role, int64_t channels) {
  const Tensor& p = run.param(role);
  if (p.shape != Shape{channels})
    throw Error(role + " has shape " + shape_string(p.shape) + ", expected [" +
                std::to_string(channels) + "] for the input " + shape_string(run.input(0).shape));
  return p;
}

double positive_eps(const NodeRun& run) {
  const double eps = run.node.attrs.get_float("eps");
  if (!(eps > 0)) throw Error("eps " + std::to_string(eps) + " must be positive");
  return eps;
}

// [outer, C, inner] around the channel axis given by the node's `axis` attribute.
struct ChannelLayout {
  int64_t outer = 1, channels = 1, inner = 1;
};

ChannelLayout channel_layout(const NodeRun& run, const char* op) {
  const Shape& xs = run.input(0).shape;
  if (xs.empty()) throw Error(std::string("input is a scalar; ") + op + " needs a channel axis");
  const auto axis =
      static_cast<size_t>(resolve_axis(run.node.attrs.get_int("axis"), xs.size(), "the input"));
  ChannelLayout l;
  l.channels = xs[axis];
  for (size_t i = 0; i < axis; ++i) l.outer *= xs[i];
  for (size_t i = axis + 1; i < xs.size(); ++i) l.inner *= xs[i];
  return l;
}

int64_t last_axis(const NodeRun& run) {
  const Shape& xs = run.input(0).shape;
  if (xs.empty()) throw Error("input is a scalar; the norm acts on the last axis");
  return xs.back();
}

}  // namespace

void run_batchnorm(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  // Plain variables, not a structured binding: the lambdas below capture them (clang 14
  // cannot capture structured bindings).
  const ChannelLayout layout = channel_layout(run, "batchnorm");
  const int64_t outer = layout.outer, channels = layout.channels, inner = layout.inner;
  const Tensor& w = channel_param(run, "weight", channels);
  const Tensor& b = channel_param(run, "bias", channels);
  const Tensor& mean = channel_param(run, "running_mean", channels);
  const Tensor& var = channel_param(run, "running_var", channels);
  const double eps = positive_eps(run);
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> ws(w.data), bs(b.data), ms(mean.data), vs(var.data);
    for_each_step<S>(run, xs, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      batchnorm<S>(x.data(), outer, channels, inner, ws.data(), bs.data(), ms.data(), vs.data(),
                   static_cast<S>(eps), y);
    });
  });
}

void run_normalize(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  // Plain variables, not a structured binding: the lambdas below capture them (clang 14
  // cannot capture structured bindings).
  const ChannelLayout layout = channel_layout(run, "normalize");
  const int64_t outer = layout.outer, channels = layout.channels, inner = layout.inner;
  const std::vector<double>& mean = run.node.attrs.get_floats("mean");
  const std::vector<double>& std_dev = run.node.attrs.get_floats("std");
  for (const auto* list : {&mean, &std_dev})
    if (static_cast<int64_t>(list->size()) != channels)
      throw Error(std::string("attribute '") + (list == &mean ? "mean" : "std") + "' has " +
                  std::to_string(list->size()) + " entries; give one per channel (" +
                  std::to_string(channels) + ")");
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> ms(mean), ss(std_dev);
    for_each_step<S>(run, xs, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      normalize<S>(x.data(), outer, channels, inner, ms.data(), ss.data(), y);
    });
  });
  run.stats.non_synaptic_ops = static_cast<double>(numel(xs) * run.steps());
}

void run_layernorm(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  const int64_t n = last_axis(run);
  const Tensor& w = channel_param(run, "weight", n);
  const Tensor& b = channel_param(run, "bias", n);
  const double eps = positive_eps(run);
  const int64_t rows = n == 0 ? 0 : numel(xs) / n;
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> ws(w.data), bs(b.data);
    for_each_step<S>(run, xs, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      layernorm<S>(x.data(), rows, n, ws.data(), bs.data(), static_cast<S>(eps), y);
    });
  });
  run.stats.non_synaptic_ops = static_cast<double>(numel(xs) * run.steps());
}

void run_rmsnorm(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  const int64_t n = last_axis(run);
  const Tensor& w = channel_param(run, "weight", n);
  const double eps = positive_eps(run);
  const int64_t rows = n == 0 ? 0 : numel(xs) / n;
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> ws(w.data);
    for_each_step<S>(run, xs, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      rmsnorm<S>(x.data(), rows, n, ws.data(), static_cast<S>(eps), y);
    });
  });
  run.stats.non_synaptic_ops = static_cast<double>(numel(xs) * run.steps());
}

}  // namespace ir::kernels
