// msign (ir/interpreter.h): SmoothSpike's quintic Newton-Schulz iteration, in float32 as its
// training code runs it, so a folded checkpoint uses the very matrix the model was trained with.
#include <algorithm>
#include <cmath>
#include <cstdint>

#include "ir/error.h"
#include "ir/interpreter.h"
#include "ir/kernels/eigen_maps.h"
#include "ir/kernels/parallel.h"
#include "ir/kernels/summation.h"

namespace ir {
namespace {

using kernels::RowMatrix;

// Output columns per task. Each output element is one product summed over the whole inner
// dimension whatever the panel (Eigen's depth blocking depends on that dimension only, and every
// panel but the last is a multiple of its 8-row micro-kernel, as the last is for both widths),
// so the width changes no number; 64 splits a 768-column product into 12 tasks, which two
// threads share evenly where 256 left one of them idle a third of the time (3 panels, and for
// the lower triangle of a symmetric product panels of 768, 512 and 256 rows).
constexpr int64_t kMsignPanel = 64;

int64_t msign_panels(int64_t n) { return (n + kMsignPanel - 1) / kMsignPanel; }

// out = lhs * rhs, out's column panels computed in parallel.
void product(const RowMatrix<float>& lhs, const RowMatrix<float>& rhs, RowMatrix<float>& out) {
  const Eigen::Index n = lhs.rows(), cols = rhs.cols();
  out.resize(n, cols);
  const double macs = static_cast<double>(n) * static_cast<double>(lhs.cols() * cols);
  kernels::parallel_tasks(
      msign_panels(cols), macs, kernels::parallel_workers(), [&](int64_t p, int) {
        const int64_t c0 = p * kMsignPanel;
        const int64_t width = std::min<int64_t>(kMsignPanel, cols - c0);
        out.middleCols(c0, width).noalias() = lhs * rhs.middleCols(c0, width);
      });
}

// out = a a^T. The result is symmetric, so only the column panels' parts on and below the
// diagonal are multiplied and the rest is mirrored: half the work of a general product.
void symmetric_product(const RowMatrix<float>& a, RowMatrix<float>& out) {
  const Eigen::Index n = a.rows();
  out.resize(n, n);
  const double macs = 0.5 * static_cast<double>(n) * static_cast<double>(n * a.cols());
  kernels::parallel_tasks(
      msign_panels(n), macs, kernels::parallel_workers(), [&](int64_t p, int) {
        const int64_t c0 = p * kMsignPanel;
        const int64_t width = std::min<int64_t>(kMsignPanel, n - c0);
        out.block(c0, c0, n - c0, width).noalias() =
            a.middleRows(c0, n - c0) * a.middleRows(c0, width).transpose();
      });
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = i + 1; j < n; ++j) out(i, j) = out(j, i);
}

// One [n, n] block: X0 = G / (||G||_F + 1e-7); 5 times A = X X^T; B = b A + c A^2; X = a X + B X.
RowMatrix<float> newton_schulz(RowMatrix<float> x) {
  constexpr float a = 3.4445f, b = -4.7750f, c = 2.0315f;
  const float* d = x.data();
  const float norm = std::sqrt(kernels::pairwise_sum<float>(
      0, x.size(), [d](int64_t i) { return d[i] * d[i]; }));
  x /= norm + 1e-7f;
  // Each product is formed on its own and then added, as PyTorch evaluates the expression.
  RowMatrix<float> gram, square, poly, bx;
  for (int step = 0; step < 5; ++step) {
    symmetric_product(x, gram);         // A = X X^T
    symmetric_product(gram, square);    // A^2 = A A^T, A being symmetric
    poly = b * gram + c * square;
    product(poly, x, bx);
    x = a * x + bx;
  }
  return x;
}

}  // namespace

Tensor msign(const Tensor& matrix) {
  const Shape& s = matrix.shape;
  const bool square = s.size() == 2 && s[0] == s[1];
  const bool blocks = s.size() == 3 && s[1] == s[2];
  if (!square && !blocks)
    throw Error("msign takes a square matrix [n, n] or blocks [B, n, n], not " +
                shape_string(s));
  if (static_cast<int64_t>(matrix.data.size()) != matrix.numel())
    throw Error("msign: the matrix holds " + std::to_string(matrix.data.size()) +
                " elements but its shape " + shape_string(s) + " needs " +
                std::to_string(matrix.numel()));
  const int64_t count = blocks ? s[0] : 1;
  const int64_t n = s.back();
  Tensor out;
  out.shape = s;
  out.dtype = DType::f32;
  out.data.resize(matrix.data.size());
  for (int64_t k = 0; k < count; ++k) {
    const double* src = matrix.data.data() + k * n * n;
    RowMatrix<float> g(n, n);
    for (int64_t i = 0; i < n * n; ++i) g.data()[i] = static_cast<float>(src[i]);
    const RowMatrix<float> h = newton_schulz(std::move(g));
    double* dst = out.data.data() + k * n * n;
    for (int64_t i = 0; i < n * n; ++i) dst[i] = static_cast<double>(h.data()[i]);
  }
  return out;
}

}  // namespace ir
