#include "ir/kernels/orthogonal.h"

#include <algorithm>

#include "ir/kernels/eigen_maps.h"
#include "ir/kernels/parallel.h"

namespace ir::kernels {

template <class S>
void orthogonal(const S* x, int64_t rows, int64_t n, const S* h, int64_t blocks, bool transpose,
                S* y) {
  const int64_t m = n / blocks, panels = panel_count(m);
  const double macs = static_cast<double>(rows) * static_cast<double>(n * m);
  // Tasks are (block j, output panel p): y_j[:, p] = x_j H_j[:, p] (or x_j (H_j[p, :])^T).
  parallel_tasks(blocks * panels, macs, parallel_workers(), [&](int64_t task, int) {
    const int64_t j = task / panels, c0 = (task % panels) * kPanelColumns;
    const int64_t width = std::min(kPanelColumns, m - c0);
    StridedView<S> xj(x + j * m, rows, m, Eigen::OuterStride<>(n));
    MatrixView<S> hj(h + j * m * m, m, m);
    MutableStridedView<S> yj(y + j * m + c0, rows, width, Eigen::OuterStride<>(n));
    if (transpose)
      yj.noalias() = xj * hj.middleRows(c0, width).transpose();
    else
      yj.noalias() = xj * hj.middleCols(c0, width);
  });
}

template void orthogonal<float>(const float*, int64_t, int64_t, const float*, int64_t, bool,
                                float*);
template void orthogonal<double>(const double*, int64_t, int64_t, const double*, int64_t, bool,
                                 double*);

void run_orthogonal(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  const Tensor& matrix = run.param("matrix");
  if (xs.empty()) throw Error("input is a scalar; orthogonal acts on the last axis of [..., n]");
  const int64_t n = xs.back();
  const Shape& ms = matrix.shape;
  int64_t blocks = 0;
  if (ms.size() == 2 && ms[0] == n && ms[1] == n) blocks = 1;
  if (ms.size() == 3 && ms[1] == ms[2] && ms[0] >= 1 && ms[0] * ms[1] == n) blocks = ms[0];
  if (blocks == 0)
    throw Error("matrix has shape " + shape_string(ms) + " but the input " + shape_string(xs) +
                " needs [" + std::to_string(n) + ", " + std::to_string(n) +
                "] or block-diagonal [B, n/B, n/B] with B * n/B = " + std::to_string(n));
  const bool transpose = run.node.attrs.get_bool("transpose", false);
  const bool use_msign = run.node.attrs.get_bool("msign", false);
  const std::vector<double>& h =
      use_msign ? run.msign_of(run.node.params.at("matrix")) : matrix.data;
  const int64_t rows = n == 0 ? 0 : numel(xs) / n;
  const double dense_macs =
      static_cast<double>(rows) * static_cast<double>(n) * static_cast<double>(n / blocks);
  with_scalar(run.precision, [&]<class S>() {
    const Array<S> hs(h);
    for_all_steps_stacked<S>(run, xs, [&](const S* x, int64_t steps, S* y) {
      orthogonal<S>(x, steps * rows, n, hs.data(), blocks, transpose, y);
    });
  });
  for (int64_t t = 0; t < run.steps(); ++t)
    count_synaptic(run.stats, run.input_value(0), run.input(0).at(t), dense_macs);
  run.stats.dense_macs = dense_macs;
}

}  // namespace ir::kernels
