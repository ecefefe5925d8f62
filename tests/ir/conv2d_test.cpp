// conv2d against a direct convolution: stride, padding, groups (depthwise too), pad values,
// bias, in float64 and float32.
#include <gtest/gtest.h>

#include <cmath>

#include "ir/error.h"
#include "tests/ir/interpreter_graph.h"

using namespace interpreter_graph;
using ir::Op;
using ir::Precision;

namespace {

struct ConvCase {
  const char* label;
  int64_t ci, h, w, co, k, stride, padding, groups;
  bool bias;
  bool pad_values;
};

// y[o, a, b] = bias[o] + sum over c, i, j of w[o, c, i, j] x_padded[g c0 + c, a s + i, b s + j].
std::vector<double> direct_conv(const ConvCase& c, const std::vector<double>& x,
                                const std::vector<double>& w, const std::vector<double>& bias,
                                const std::vector<double>& pad, int64_t ho, int64_t wo) {
  const int64_t cig = c.ci / c.groups, cog = c.co / c.groups;
  std::vector<double> y(static_cast<size_t>(c.co * ho * wo));
  for (int64_t o = 0; o < c.co; ++o)
    for (int64_t a = 0; a < ho; ++a)
      for (int64_t b = 0; b < wo; ++b) {
        long double sum = c.bias ? bias[static_cast<size_t>(o)] : 0.0;
        for (int64_t cc = 0; cc < cig; ++cc) {
          const int64_t ch = (o / cog) * cig + cc;
          for (int64_t i = 0; i < c.k; ++i)
            for (int64_t j = 0; j < c.k; ++j) {
              const int64_t r = a * c.stride - c.padding + i, s = b * c.stride - c.padding + j;
              const bool inside = r >= 0 && r < c.h && s >= 0 && s < c.w;
              const double v = inside ? x[static_cast<size_t>((ch * c.h + r) * c.w + s)]
                                      : (pad.empty() ? 0.0 : pad[static_cast<size_t>(ch)]);
              sum += static_cast<long double>(
                         w[static_cast<size_t>(((o * cig + cc) * c.k + i) * c.k + j)]) *
                     v;
            }
        }
        y[static_cast<size_t>((o * ho + a) * wo + b)] = static_cast<double>(sum);
      }
  return y;
}

void check_case(const ConvCase& c, Precision precision) {
  const int64_t ho = (c.h + 2 * c.padding - c.k) / c.stride + 1;
  const int64_t wo = (c.w + 2 * c.padding - c.k) / c.stride + 1;
  std::vector<double> x = random_values(static_cast<size_t>(c.ci * c.h * c.w), 11);
  std::vector<double> w = random_values(static_cast<size_t>(c.co * (c.ci / c.groups) * c.k * c.k), 12);
  std::vector<double> bias = random_values(static_cast<size_t>(c.co), 13);
  std::vector<double> pad = c.pad_values ? random_values(static_cast<size_t>(c.ci), 14, 0.5, 2.0)
                                         : std::vector<double>{};
  if (precision == Precision::f32) {
    x = as_f32(x);
    w = as_f32(w);
    bias = as_f32(bias);
    pad = as_f32(pad);
  }
  TestGraph g;
  const auto in = g.input("x", {c.ci, c.h, c.w});
  g.param("conv.weight", {c.co, c.ci / c.groups, c.k, c.k}, w);
  std::map<std::string, std::string> params{{"weight", "conv.weight"}};
  if (c.bias) {
    g.param("conv.bias", {c.co}, bias);
    params["bias"] = "conv.bias";
  }
  ir::Attrs a = attrs({{"stride", c.stride}, {"padding", c.padding}, {"groups", c.groups}});
  if (c.pad_values) a.set("pad_value", pad);
  g.output(g.node(Op::conv2d, "conv", {in}, {{c.co, ho, wo}}, a, params));
  const ir::RunResult r = run(g, {{"x", tensor({c.ci, c.h, c.w}, x)}}, precision);
  const std::vector<double>& y = r.values.at("conv").steps.at(0);
  const std::vector<double> expected = direct_conv(c, x, w, bias, pad, ho, wo);
  ASSERT_EQ(y.size(), expected.size());
  const double terms = static_cast<double>((c.ci / c.groups) * c.k * c.k) + 1;
  const double tol = precision == Precision::f64 ? 1e-12 * terms : f32_tolerance(2.0, terms);
  for (size_t i = 0; i < y.size(); ++i)
    ASSERT_NEAR(y[i], expected[i], tol) << c.label << " element " << i;
  EXPECT_DOUBLE_EQ(stats_of(g, r, "conv").dense_macs,
                   static_cast<double>(c.co * ho * wo * (c.ci / c.groups) * c.k * c.k));
}

const ConvCase kCases[] = {
    {"3x3 stride 1 pad 1", 3, 6, 5, 4, 3, 1, 1, 1, true, false},
    {"7x7 stride 2 pad 3", 3, 11, 12, 5, 7, 2, 3, 1, true, false},
    {"3x3 stride 2 pad 1 no bias", 4, 8, 8, 6, 3, 2, 1, 1, false, false},
    {"grouped 3x3", 4, 7, 7, 6, 3, 1, 1, 2, true, false},
    {"depthwise 7x7 pad 3", 5, 9, 9, 5, 7, 1, 3, 5, true, false},
    {"pointwise 1x1", 6, 4, 5, 3, 1, 1, 0, 1, true, false},
    {"pad values 7x7 stride 2", 3, 10, 9, 4, 7, 2, 3, 1, true, true},
    {"pad values depthwise", 3, 5, 5, 3, 3, 1, 1, 3, false, true},
};

// Large enough (over 2^20 MACs, several position chunks) to be split over threads.
const ConvCase kLargeCases[] = {
    {"large 3x3 over threads", 8, 64, 64, 16, 3, 1, 1, 1, true, false},
    {"large depthwise over threads", 16, 64, 64, 16, 7, 1, 3, 16, true, true},
};

}  // namespace

TEST(Conv2d, MatchesADirectConvolutionWhenSplitOverThreads) {
  for (const ConvCase& c : kLargeCases)
    for (Precision precision : {Precision::f64, Precision::f32}) check_case(c, precision);
}

TEST(Conv2d, MatchesADirectConvolutionInFloat64) {
  for (const ConvCase& c : kCases) check_case(c, Precision::f64);
}

TEST(Conv2d, MatchesADirectConvolutionInFloat32) {
  for (const ConvCase& c : kCases) check_case(c, Precision::f32);
}

TEST(Conv2d, RejectsAWeightWhoseChannelsDoNotMatchNamingTheNode) {
  TestGraph g;
  const auto in = g.input("x", {3, 4, 4});
  g.param("w", {2, 2, 3, 3}, random_values(36, 1));
  g.output(g.node(Op::conv2d, "stem.conv", {in}, {{2, 4, 4}},
                  attrs({{"stride", int64_t{1}}, {"padding", int64_t{1}}}), {{"weight", "w"}}));
  try {
    run(g, {{"x", tensor({3, 4, 4}, random_values(48, 2))}});
    FAIL() << "expected an error";
  } catch (const ir::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'stem.conv' (conv2d)"), std::string::npos) << m;
    EXPECT_NE(m.find("[2, 2, 3, 3]"), std::string::npos) << m;
  }
}
