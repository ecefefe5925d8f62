// linear: y = x W^T + b over the last axis, per timestep of a timed input.
#include <gtest/gtest.h>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Op;
using ir::Precision;
using ir::Timing;

namespace {

std::vector<double> direct_linear(const std::vector<double>& x, int64_t rows, int64_t in,
                                  const std::vector<double>& w, int64_t out,
                                  const std::vector<double>* bias) {
  std::vector<double> y(static_cast<size_t>(rows * out));
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t o = 0; o < out; ++o) {
      long double sum = bias ? (*bias)[static_cast<size_t>(o)] : 0.0;
      for (int64_t i = 0; i < in; ++i)
        sum += static_cast<long double>(x[static_cast<size_t>(r * in + i)]) *
               w[static_cast<size_t>(o * in + i)];
      y[static_cast<size_t>(r * out + o)] = static_cast<double>(sum);
    }
  return y;
}

}  // namespace

TEST(Linear, MatchesXTimesWTransposedPlusBiasOverTheLastAxisInBothPrecisions) {
  const int64_t in = 37, out = 19;
  for (Precision precision : {Precision::f64, Precision::f32}) {
    for (bool with_bias : {true, false}) {
      const std::vector<double> x = as_f32(random_values(2 * 3 * in, 1));
      const std::vector<double> w = as_f32(random_values(out * in, 2));
      const std::vector<double> b = as_f32(random_values(out, 3));
      TestGraph g;
      const auto xin = g.input("x", {2, 3, in});
      g.param("fc.weight", {out, in}, w);
      std::map<std::string, std::string> params{{"weight", "fc.weight"}};
      if (with_bias) {
        g.param("fc.bias", {out}, b);
        params["bias"] = "fc.bias";
      }
      g.output(g.node(Op::linear, "fc", {xin}, {{2, 3, out}}, {}, params));
      const ir::RunResult r = run(g, {{"x", tensor({2, 3, in}, x)}}, precision);
      const std::vector<double> expected = direct_linear(x, 6, in, w, out, with_bias ? &b : nullptr);
      const std::vector<double>& y = r.values.at("fc").steps.at(0);
      const double tol = precision == Precision::f64 ? 1e-13 : f32_tolerance(4.0, in + 1);
      ASSERT_EQ(y.size(), expected.size());
      for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], expected[i], tol) << i;
      if (precision == Precision::f32) {
        EXPECT_EQ(y, as_f32(y)) << "f32 results are float32 numbers";
      }
    }
  }
}

TEST(Linear, AppliesTheSameWeightsToEachTimestepOfATimedInput) {
  const int64_t in = 8, out = 5, T = 3;
  const std::vector<double> w = random_values(out * in, 4), b = random_values(out, 5);
  std::vector<std::vector<double>> steps;
  for (int64_t t = 0; t < T; ++t)
    steps.push_back(random_values(4 * in, 10 + static_cast<uint32_t>(t)));
  TestGraph g(T);
  const auto xin = g.input("x", {4, in}, ir::Domain::real, Timing::timed);
  g.param("w", {out, in}, w);
  g.param("b", {out}, b);
  g.output(g.node(Op::linear, "fc", {xin}, {{4, out}, ir::Domain::real, Timing::timed}, {},
                  {{"weight", "w"}, {"bias", "b"}}));
  ir::RunOptions options;
  options.feeds["x"] = timed_trace({4, in}, steps);
  const ir::RunResult r = run(g, {}, Precision::f64, options);
  const ir::Trace& y = r.values.at("fc");
  ASSERT_EQ(y.steps.size(), static_cast<size_t>(T));
  for (int64_t t = 0; t < T; ++t) {
    const std::vector<double> expected =
        direct_linear(steps[static_cast<size_t>(t)], 4, in, w, out, &b);
    for (size_t i = 0; i < expected.size(); ++i)
      EXPECT_NEAR(y.steps[static_cast<size_t>(t)][i], expected[i], 1e-13) << "t=" << t;
  }
  EXPECT_EQ(stats_of(g, r, "fc").executions, T);
  EXPECT_DOUBLE_EQ(stats_of(g, r, "fc").dense_macs, 4.0 * in * out);
}

TEST(Linear, MatchesTheDirectProductWhenItsOutputPanelsAreSplitOverThreads) {
  const int64_t rows = 40, in = 300, out = 600;  // 7.2 M MACs, three output panels
  for (Precision precision : {Precision::f64, Precision::f32}) {
    const std::vector<double> x = as_f32(random_values(rows * in, 6));
    const std::vector<double> w = as_f32(random_values(out * in, 7));
    const std::vector<double> b = as_f32(random_values(out, 8));
    TestGraph g;
    const auto xin = g.input("x", {rows, in});
    g.param("w", {out, in}, w);
    g.param("b", {out}, b);
    g.output(g.node(Op::linear, "fc", {xin}, {{rows, out}}, {}, {{"weight", "w"}, {"bias", "b"}}));
    const ir::RunResult r = run(g, {{"x", tensor({rows, in}, x)}}, precision);
    const std::vector<double> expected = direct_linear(x, rows, in, w, out, &b);
    const std::vector<double>& y = r.values.at("fc").steps.at(0);
    const double tol = precision == Precision::f64 ? 1e-12 : f32_tolerance(8.0, in + 1);
    for (size_t i = 0; i < y.size(); ++i) ASSERT_NEAR(y[i], expected[i], tol) << i;
  }
}

TEST(Linear, RejectsAWeightOfTheWrongWidthNamingTheNodeAndShapes) {
  TestGraph g;
  const auto xin = g.input("x", {2, 6});
  g.param("w", {3, 5}, random_values(15, 1));
  g.output(g.node(Op::linear, "proj", {xin}, {{2, 3}}, {}, {{"weight", "w"}}));
  try {
    run(g, {{"x", tensor({2, 6}, random_values(12, 2))}});
    FAIL() << "expected an error";
  } catch (const ir::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'proj' (linear)"), std::string::npos) << m;
    EXPECT_NE(m.find("[3, 5]"), std::string::npos) << m;
    EXPECT_NE(m.find("[2, 6]"), std::string::npos) << m;
  }
}
