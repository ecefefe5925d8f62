#include "ir/kernels/linear.h"

#include <algorithm>

#include "ir/kernels/eigen_maps.h"
#include "ir/kernels/parallel.h"

namespace ir::kernels {

template <class S>
void linear(const S* x, int64_t rows, int64_t in, const S* weight, int64_t out, const S* bias,
            S* y) {
  MatrixView<S> xm(x, rows, in);
  const double macs = static_cast<double>(rows) * static_cast<double>(in * out);
  // Output features in panels: panel p is x times rows [o0, o0 + width) of W, transposed.
  parallel_tasks(panel_count(out), macs, parallel_workers(), [&](int64_t p, int) {
    const int64_t o0 = p * kPanelColumns, width = std::min(kPanelColumns, out - o0);
    MatrixView<S> w(weight + o0 * in, width, in);
    MutableStridedView<S> ym(y + o0, rows, width, Eigen::OuterStride<>(out));
    ym.noalias() = xm * w.transpose();
    if (bias)
      for (int64_t r = 0; r < rows; ++r)
        for (int64_t o = 0; o < width; ++o) ym(r, o) += bias[o0 + o];
  });
}

template void linear<float>(const float*, int64_t, int64_t, const float*, int64_t,
                            const float*, float*);
template void linear<double>(const double*, int64_t, int64_t, const double*, int64_t,
                             const double*, double*);

void run_linear(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  const Tensor& weight = run.param("weight");
  const Tensor* bias = run.optional_param("bias");
  if (xs.empty()) throw Error("input is a scalar; linear acts on the last axis of [..., in]");
  const int64_t in = xs.back();
  if (weight.shape.size() != 2 || weight.shape[1] != in)
    throw Error("weight has shape " + shape_string(weight.shape) + " but the input " +
                shape_string(xs) + " needs [out, " + std::to_string(in) + "]");
  const int64_t out = weight.shape[0];
  if (bias && bias->shape != Shape{out})
    throw Error("bias has shape " + shape_string(bias->shape) + ", expected [" +
                std::to_string(out) + "]");
  const int64_t rows = in == 0 ? 0 : numel(xs) / in;
  Shape out_shape = xs;
  out_shape.back() = out;
  const double dense_macs = static_cast<double>(rows) * static_cast<double>(in * out);
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> w(weight.data), b = param_array<S>(bias);
    for_all_steps_stacked<S>(run, out_shape, [&](const S* x, int64_t steps, S* y) {
      linear<S>(x, steps * rows, in, w.data(), out, bias ? b.data() : nullptr, y);
    });
  });
  for (int64_t t = 0; t < run.steps(); ++t)
    count_synaptic(run.stats, run.input_value(0), run.input(0).at(t), dense_macs);
  run.stats.dense_macs = dense_macs;
}

}  // namespace ir::kernels
