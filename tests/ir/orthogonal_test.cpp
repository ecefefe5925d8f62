// orthogonal: x H and x H^T, dense and block-diagonal, and H = msign(matrix) in training form.
#include <gtest/gtest.h>

#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Op;
using ir::Precision;

namespace {

// y = x * H (or H^T) with H block-diagonal from `blocks` [m, m] blocks.
std::vector<double> direct(const std::vector<double>& x, int64_t rows, int64_t n,
                           const std::vector<double>& h, int64_t blocks, bool transpose) {
  const int64_t m = n / blocks;
  std::vector<double> y(static_cast<size_t>(rows * n), 0.0);
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t j = 0; j < blocks; ++j)
      for (int64_t col = 0; col < m; ++col) {
        long double sum = 0;
        for (int64_t i = 0; i < m; ++i) {
          const int64_t hi = transpose ? col * m + i : i * m + col;
          sum += static_cast<long double>(x[static_cast<size_t>(r * n + j * m + i)]) *
                 h[static_cast<size_t>(j * m * m + hi)];
        }
        y[static_cast<size_t>(r * n + j * m + col)] = static_cast<double>(sum);
      }
  return y;
}

ir::RunResult run_orthogonal(const std::vector<double>& x, int64_t rows, int64_t n,
                             const ir::Shape& matrix_shape, const std::vector<double>& h,
                             bool transpose, bool msign, Precision precision,
                             TestGraph* out_graph = nullptr) {
  TestGraph g;
  const auto in = g.input("x", {rows, n});
  g.param("H", matrix_shape, h);
  g.output(g.node(Op::orthogonal, "rot", {in}, {{rows, n}},
                  attrs({{"transpose", transpose}, {"msign", msign}}), {{"matrix", "H"}}));
  ir::RunResult r = run(g, {{"x", tensor({rows, n}, x)}}, precision);
  if (out_graph) *out_graph = g;
  return r;
}

}  // namespace

TEST(Orthogonal, MultipliesByTheDenseMatrixOrItsTransposeInBothPrecisions) {
  const int64_t rows = 3, n = 12;
  const std::vector<double> x = as_f32(random_values(rows * n, 1));
  const std::vector<double> h = as_f32(random_values(n * n, 2));
  for (Precision precision : {Precision::f64, Precision::f32})
    for (bool transpose : {false, true}) {
      const ir::RunResult r = run_orthogonal(x, rows, n, {n, n}, h, transpose, false, precision);
      const std::vector<double> expected = direct(x, rows, n, h, 1, transpose);
      const std::vector<double>& y = r.values.at("rot").steps.at(0);
      const double tol = precision == Precision::f64 ? 1e-13 : f32_tolerance(4.0, n);
      for (size_t i = 0; i < y.size(); ++i)
        ASSERT_NEAR(y[i], expected[i], tol) << "transpose=" << transpose << " element " << i;
    }
}

TEST(Orthogonal, AppliesBlockJOfABlockDiagonalMatrixToSliceJ) {
  const int64_t rows = 2, n = 12, blocks = 3;
  const std::vector<double> x = random_values(rows * n, 3);
  const std::vector<double> h = random_values(blocks * 4 * 4, 4);
  for (bool transpose : {false, true}) {
    TestGraph g;
    const ir::RunResult r =
        run_orthogonal(x, rows, n, {blocks, 4, 4}, h, transpose, false, Precision::f64, &g);
    const std::vector<double> expected = direct(x, rows, n, h, blocks, transpose);
    const std::vector<double>& y = r.values.at("rot").steps.at(0);
    for (size_t i = 0; i < y.size(); ++i)
      ASSERT_NEAR(y[i], expected[i], 1e-13) << "transpose=" << transpose << " element " << i;
    EXPECT_DOUBLE_EQ(stats_of(g, r, "rot").dense_macs, static_cast<double>(rows * n * n / blocks));
  }
}

TEST(Orthogonal, UsesMsignOfTheMatrixInTrainingForm) {
  const int64_t rows = 2, n = 8;
  const std::vector<double> x = random_values(rows * n, 5);
  const std::vector<double> raw = random_values(2 * 4 * 4, 6);
  const ir::Tensor h = ir::msign(tensor({2, 4, 4}, raw));
  const ir::RunResult r =
      run_orthogonal(x, rows, n, {2, 4, 4}, raw, true, true, Precision::f64);
  const std::vector<double> expected = direct(x, rows, n, h.data, 2, true);
  const std::vector<double>& y = r.values.at("rot").steps.at(0);
  for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], expected[i], 1e-13) << i;
}

TEST(Orthogonal, EachMsignNodeUsesMsignOfItsOwnKeyWhenKeysRepeatAndInterleave) {
  const int64_t n = 6;
  const std::vector<double> raw1 = random_values(n * n, 7), raw2 = random_values(n * n, 9);
  const ir::Tensor h1 = ir::msign(tensor({n, n}, raw1)), h2 = ir::msign(tensor({n, n}, raw2));
  TestGraph g;
  const auto in = g.input("x", {1, n});
  g.param("H1", {n, n}, raw1);
  g.param("H2", {n, n}, raw2);
  const auto back = g.node(Op::orthogonal, "back", {in}, {{1, n}},
                           attrs({{"transpose", true}, {"msign", true}}), {{"matrix", "H1"}});
  const auto mid = g.node(Op::orthogonal, "mid", {back}, {{1, n}},
                          attrs({{"transpose", false}, {"msign", true}}), {{"matrix", "H2"}});
  g.output(g.node(Op::orthogonal, "forward", {mid}, {{1, n}},
                  attrs({{"transpose", false}, {"msign", true}}), {{"matrix", "H1"}}));
  const std::vector<double> x = random_values(n, 8);
  const ir::RunResult r = run(g, {{"x", tensor({1, n}, x)}});
  const std::vector<double> expected = direct(
      direct(direct(x, 1, n, h1.data, 1, true), 1, n, h2.data, 1, false), 1, n, h1.data, 1,
      false);
  const std::vector<double>& y = r.values.at("forward").steps.at(0);
  for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], expected[i], 1e-13) << i;
}
