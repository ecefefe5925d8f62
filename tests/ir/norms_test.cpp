// batchnorm ([C,H,W] along axis 0 and [N,C] along the last axis), normalize, layernorm and
// rmsnorm against their formulas in long double.
#include <gtest/gtest.h>

#include <cmath>

#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Op;
using ir::Precision;

namespace {

void expect_near_all(const std::vector<double>& y, const std::vector<double>& expected,
                     Precision precision, double scale, double terms) {
  ASSERT_EQ(y.size(), expected.size());
  const double tol = precision == Precision::f64 ? 1e-13 * scale * terms
                                                 : f32_tolerance(scale, terms);
  for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], expected[i], tol) << "element " << i;
}

struct BnParams {
  std::vector<double> w, b, mean, var;
};

BnParams bn_params(int64_t c) {
  return {as_f32(random_values(c, 21)), as_f32(random_values(c, 22)),
          as_f32(random_values(c, 23)), as_f32(random_values(c, 24, 0.1, 2.0))};
}

void add_bn(TestGraph& g, const BnParams& p, int64_t c) {
  g.param("bn.weight", {c}, p.w);
  g.param("bn.bias", {c}, p.b);
  g.param("bn.running_mean", {c}, p.mean);
  g.param("bn.running_var", {c}, p.var);
}

const std::map<std::string, std::string> kBnRoles{{"weight", "bn.weight"},
                                                  {"bias", "bn.bias"},
                                                  {"running_mean", "bn.running_mean"},
                                                  {"running_var", "bn.running_var"}};

long double bn(long double x, const BnParams& p, size_t c, double eps) {
  return (x - p.mean[c]) / std::sqrt(static_cast<long double>(p.var[c]) + eps) * p.w[c] + p.b[c];
}

}  // namespace

TEST(Batchnorm, NormalisesEachChannelOfACHWImageAlongAxis0) {
  const int64_t C = 3, H = 4, W = 5;
  for (Precision precision : {Precision::f64, Precision::f32}) {
    const BnParams p = bn_params(C);
    const std::vector<double> x = as_f32(random_values(C * H * W, 25, -3, 3));
    TestGraph g;
    const auto in = g.input("x", {C, H, W});
    add_bn(g, p, C);
    g.output(g.node(Op::batchnorm, "bn", {in}, {{C, H, W}},
                    attrs({{"axis", int64_t{0}}, {"eps", 1e-5}}), kBnRoles));
    const ir::RunResult r = run(g, {{"x", tensor({C, H, W}, x)}}, precision);
    std::vector<double> expected(x.size());
    for (size_t i = 0; i < x.size(); ++i)
      expected[i] = static_cast<double>(bn(x[i], p, i / static_cast<size_t>(H * W), 1e-5));
    expect_near_all(r.values.at("bn").steps.at(0), expected, precision, 10.0, 4);
    EXPECT_EQ(stats_of(g, r, "bn").non_synaptic_ops, 0) << "BN folds into weights: not counted";
  }
}

TEST(Batchnorm, NormalisesEachFeatureOfNByCAlongTheLastAxis) {
  const int64_t N = 6, C = 4;
  for (Precision precision : {Precision::f64, Precision::f32}) {
    const BnParams p = bn_params(C);
    const std::vector<double> x = as_f32(random_values(N * C, 26, -3, 3));
    TestGraph g;
    const auto in = g.input("x", {N, C});
    add_bn(g, p, C);
    g.output(g.node(Op::batchnorm, "bn", {in}, {{N, C}},
                    attrs({{"axis", int64_t{-1}}, {"eps", 1e-5}}), kBnRoles));
    const ir::RunResult r = run(g, {{"x", tensor({N, C}, x)}}, precision);
    std::vector<double> expected(x.size());
    for (size_t i = 0; i < x.size(); ++i)
      expected[i] = static_cast<double>(bn(x[i], p, i % static_cast<size_t>(C), 1e-5));
    expect_near_all(r.values.at("bn").steps.at(0), expected, precision, 10.0, 4);
  }
}

TEST(Normalize, SubtractsTheMeanAndDividesByTheStdOfEachChannel) {
  TestGraph g;
  const auto in = g.input("x", {2, 1, 2});
  g.output(g.node(Op::normalize, "norm", {in}, {{2, 1, 2}},
                  attrs({{"axis", int64_t{0}},
                         {"mean", std::vector<double>{0.5, 0.25}},
                         {"std", std::vector<double>{0.5, 2.0}}})));
  const ir::RunResult r = run(g, {{"x", tensor({2, 1, 2}, {1.0, 0.0, 0.25, 4.25})}});
  EXPECT_EQ(r.values.at("norm").steps.at(0), (std::vector<double>{1.0, -1.0, 0.0, 2.0}));
  EXPECT_EQ(stats_of(g, r, "norm").non_synaptic_ops, 4);
}

TEST(Layernorm, UsesTheBiasedVarianceOfEachRowWithWeightAndBias) {
  const int64_t rows = 5, n = 48;
  for (Precision precision : {Precision::f64, Precision::f32}) {
    const std::vector<double> x = as_f32(random_values(rows * n, 31, -2, 5));
    const std::vector<double> w = as_f32(random_values(n, 32)), b = as_f32(random_values(n, 33));
    TestGraph g;
    const auto in = g.input("x", {rows, n});
    g.param("ln.weight", {n}, w);
    g.param("ln.bias", {n}, b);
    g.output(g.node(Op::layernorm, "ln", {in}, {{rows, n}}, attrs({{"eps", 1e-12}}),
                    {{"weight", "ln.weight"}, {"bias", "ln.bias"}}));
    const ir::RunResult r = run(g, {{"x", tensor({rows, n}, x)}}, precision);
    std::vector<double> expected(x.size());
    for (int64_t row = 0; row < rows; ++row) {
      long double mu = 0, var = 0;
      for (int64_t i = 0; i < n; ++i) mu += x[static_cast<size_t>(row * n + i)];
      mu /= n;
      for (int64_t i = 0; i < n; ++i) {
        const long double d = x[static_cast<size_t>(row * n + i)] - mu;
        var += d * d;
      }
      var /= n;
      for (int64_t i = 0; i < n; ++i) {
        const auto k = static_cast<size_t>(row * n + i);
        expected[k] = static_cast<double>((x[k] - mu) / std::sqrt(var + 1e-12L) *
                                              w[static_cast<size_t>(i)] +
                                          b[static_cast<size_t>(i)]);
      }
    }
    expect_near_all(r.values.at("ln").steps.at(0), expected, precision, 4.0, 3.0 * n);
    EXPECT_EQ(stats_of(g, r, "ln").non_synaptic_ops, rows * n);
  }
}

TEST(Rmsnorm, DividesEachRowByItsRootMeanSquareTimesWeight) {
  const int64_t rows = 3, n = 64;
  for (Precision precision : {Precision::f64, Precision::f32}) {
    const std::vector<double> x = as_f32(random_values(rows * n, 41, -3, 3));
    const std::vector<double> w = as_f32(random_values(n, 42));
    TestGraph g;
    const auto in = g.input("x", {rows, n});
    g.param("rms.weight", {n}, w);
    g.output(g.node(Op::rmsnorm, "rms", {in}, {{rows, n}}, attrs({{"eps", 1e-12}}),
                    {{"weight", "rms.weight"}}));
    const ir::RunResult r = run(g, {{"x", tensor({rows, n}, x)}}, precision);
    std::vector<double> expected(x.size());
    for (int64_t row = 0; row < rows; ++row) {
      long double ms = 0;
      for (int64_t i = 0; i < n; ++i) {
        const long double v = x[static_cast<size_t>(row * n + i)];
        ms += v * v;
      }
      ms /= n;
      for (int64_t i = 0; i < n; ++i) {
        const auto k = static_cast<size_t>(row * n + i);
        expected[k] =
            static_cast<double>(x[k] / std::sqrt(ms + 1e-12L) * w[static_cast<size_t>(i)]);
      }
    }
    expect_near_all(r.values.at("rms").steps.at(0), expected, precision, 4.0, 2.0 * n);
    EXPECT_EQ(stats_of(g, r, "rms").non_synaptic_ops, rows * n);
  }
}
