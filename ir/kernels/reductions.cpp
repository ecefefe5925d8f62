#include "ir/kernels/reductions.h"

namespace ir::kernels {

void run_mean_t(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Trace& x = run.input(0);
  if (x.timing != Timing::timed)
    throw Error("input '" + run.input_value(0).name +
                "' is fixed; mean_t averages a timed value over its timesteps");
  const auto n = static_cast<size_t>(numel(x.shape));
  const int64_t T = run.graph.timesteps;
  with_scalar(run.precision, [&]<class S>() {
    for_each_step<S>(run, x.shape, [&](int64_t, S* y) {
      for (int64_t t = 0; t < T; ++t) {
        const Array<S> xt(x.at(t));
        for (size_t i = 0; i < n; ++i) y[i] += xt[i];
      }
      const S steps = static_cast<S>(T);
      for (size_t i = 0; i < n; ++i) y[i] /= steps;
    });
  });
  run.stats.non_synaptic_ops = static_cast<double>(numel(x.shape) * T);
}

void run_mean_axis(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  if (xs.empty()) throw Error("input is a scalar; mean_axis needs an axis to average");
  const auto axis =
      static_cast<size_t>(resolve_axis(run.node.attrs.get_int("axis"), xs.size(), "the input"));
  int64_t outer = 1, inner = 1;
  for (size_t i = 0; i < axis; ++i) outer *= xs[i];
  for (size_t i = axis + 1; i < xs.size(); ++i) inner *= xs[i];
  const int64_t len = xs[axis];
  if (len == 0) throw Error("axis " + std::to_string(axis) + " of " + shape_string(xs) +
                            " is empty; its mean is undefined");
  Shape out_shape = xs;
  out_shape.erase(out_shape.begin() + static_cast<std::ptrdiff_t>(axis));
  with_scalar(run.precision, [&]<class S>() {
    for_each_step<S>(run, out_shape, [&](int64_t t, S* y) {
      const Array<S> x(run.input(0).at(t));
      const S count = static_cast<S>(len);
      for (int64_t o = 0; o < outer; ++o)
        for (int64_t i = 0; i < inner; ++i) {
          S sum = 0;
          for (int64_t a = 0; a < len; ++a)
            sum += x[static_cast<size_t>((o * len + a) * inner + i)];
          y[o * inner + i] = sum / count;
        }
    });
  });
  run.stats.non_synaptic_ops = static_cast<double>(numel(xs) * run.steps());
}

}  // namespace ir::kernels
