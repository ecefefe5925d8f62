// The fixed-point conv2d and linear weighted sums against the definition (docs/ir.md,
// "Fixed-point form") computed the plain way, on random codes: sparse spikes, multispike counts
// and dense wide codes; groups, depthwise, stride, padding with pad codes; the int32 and the
// int64 accumulation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

#include "ir/kernels/fixed_synaptic.h"

namespace {

using ir::kernels::FixedConvGeometry;
using ir::kernels::FixedConvWeights;
using ir::kernels::FixedLinearWeights;

// Random codes in [lo, hi], zero with probability `zero`.
std::vector<int64_t> random_codes(size_t n, int64_t lo, int64_t hi, double zero, uint32_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int64_t> value(lo, hi);
  std::bernoulli_distribution silent(zero);
  std::vector<int64_t> v(n);
  for (int64_t& x : v) x = silent(rng) ? 0 : value(rng);
  return v;
}

std::vector<int64_t> reference_conv(const FixedConvGeometry& g, const std::vector<int64_t>& w,
                                    const std::vector<int64_t>& x,
                                    const std::vector<int64_t>& pad_code) {
  const int64_t ho = g.out_h(), wo = g.out_w(), cig = g.in_per_group();
  std::vector<int64_t> acc(static_cast<size_t>(g.out_channels * ho * wo), 0);
  for (int64_t o = 0; o < g.out_channels; ++o)
    for (int64_t r = 0; r < ho; ++r)
      for (int64_t q = 0; q < wo; ++q) {
        int64_t sum = 0;
        for (int64_t c = 0; c < cig; ++c)
          for (int64_t i = 0; i < g.kernel_h; ++i)
            for (int64_t j = 0; j < g.kernel_w; ++j) {
              const int64_t in_c = o / g.out_per_group() * cig + c;
              const int64_t hi = r * g.stride - g.padding + i, wi = q * g.stride - g.padding + j;
              const bool inside = hi >= 0 && hi < g.height && wi >= 0 && wi < g.width;
              const int64_t code =
                  inside ? x[static_cast<size_t>((in_c * g.height + hi) * g.width + wi)]
                         : pad_code[static_cast<size_t>(in_c)];
              sum += w[static_cast<size_t>(((o * cig + c) * g.kernel_h + i) * g.kernel_w + j)] *
                     code;
            }
        acc[static_cast<size_t>((o * ho + r) * wo + q)] = sum;
      }
  return acc;
}

struct ConvCase {
  const char* name;
  FixedConvGeometry g;
  int64_t code_lo, code_hi;
  double zero;
  int64_t weight_max;
  int64_t pad_lo, pad_hi;
};

void expect_conv_matches_reference(const ConvCase& k, uint32_t seed) {
  const FixedConvGeometry& g = k.g;
  const auto wn = static_cast<size_t>(g.out_channels * g.in_per_group() * g.kernel_h * g.kernel_w);
  const std::vector<int64_t> w = random_codes(wn, -k.weight_max, k.weight_max, 0.1, seed);
  const std::vector<int64_t> x = random_codes(
      static_cast<size_t>(g.in_channels * g.height * g.width), k.code_lo, k.code_hi, k.zero,
      seed + 1);
  const std::vector<int64_t> pad =
      random_codes(static_cast<size_t>(g.in_channels), k.pad_lo, k.pad_hi, 0.0, seed + 2);
  const FixedConvWeights weights(g, w);
  std::vector<int64_t> acc(static_cast<size_t>(g.out_channels * g.plane()), -1);
  weights.sums(x.data(), pad.data(), acc.data());
  EXPECT_EQ(acc, reference_conv(g, w, x, pad)) << k.name;
}

TEST(FixedConvSums, EqualTheDefinitionOnEveryGeometryAndCodeRange) {
  const int64_t big = int64_t{1} << 40;
  const ConvCase cases[] = {
      {"spikes 3x3 s1 p1", {16, 9, 11, 24, 3, 3, 1, 1, 1}, 0, 1, 0.8, 127, 0, 0},
      {"multispike counts 3x3 s2 p1", {8, 12, 10, 32, 3, 3, 2, 1, 1}, 0, 4, 0.7, 127, 0, 0},
      {"dense image 7x7 s2 p3 pad codes", {3, 20, 18, 16, 7, 7, 2, 3, 1}, -2000, 2000, 0.0, 127,
       -300, 300},
      {"1x1 pointwise", {32, 5, 6, 40, 1, 1, 1, 0, 1}, 0, 4, 0.6, 127, 0, 0},
      {"grouped 2 groups", {16, 7, 7, 32, 3, 3, 1, 1, 2}, 0, 4, 0.5, 127, 0, 0},
      {"depthwise 7x7 p3", {12, 14, 13, 12, 7, 7, 1, 3, 12}, 0, 4, 0.6, 127, 1, 3},
      {"depthwise 3x3 s2", {6, 9, 9, 6, 3, 3, 2, 1, 6}, 0, 4, 0.6, 127, 0, 0},
      {"narrow groups of 2 outputs", {8, 8, 8, 8, 3, 3, 1, 1, 4}, 0, 4, 0.5, 127, 0, 0},
      {"kernel wider than tall, no padding", {4, 10, 12, 16, 2, 5, 3, 0, 1}, -5, 5, 0.3, 127, 0,
       0},
      {"int64 sums: wide codes", {8, 6, 6, 16, 3, 3, 1, 1, 1}, -big, big, 0.2, 127, -big, big},
      {"int64 sums: wide depthwise", {4, 6, 6, 4, 3, 3, 1, 1, 4}, -big, big, 0.2, 1000, 0, 0},
      {"int64 sums: weights beyond 31 bits", {4, 5, 5, 8, 3, 3, 1, 1, 1}, 0, 4, 0.5, big, 0, 0},
      // Outputs in register-held chunks (64 int32, 32 int64 lanes) and a remainder.
      {"chunks and a remainder", {8, 7, 9, 130, 3, 3, 1, 1, 1}, 0, 4, 0.6, 127, 0, 0},
      {"int64 chunks and a remainder", {4, 6, 6, 40, 3, 3, 2, 1, 1}, -big, big, 0.3, 127, -5, 5},
      // Large enough (over 2^20 multiply-adds) to run on the worker pool.
      {"pooled events", {32, 30, 29, 64, 3, 3, 1, 1, 1}, 0, 4, 0.8, 127, 0, 0},
      {"pooled depthwise", {64, 40, 40, 64, 7, 7, 1, 3, 64}, 0, 4, 0.5, 127, 0, 0},
  };
  for (const ConvCase& k : cases)
    for (uint32_t seed : {1u, 2u}) expect_conv_matches_reference(k, seed * 10);
}

TEST(FixedConvSums, AllSilentInputWithoutPaddingGivesZeroSums) {
  const FixedConvGeometry g{8, 6, 6, 16, 3, 3, 1, 1, 1};
  const FixedConvWeights weights(g, random_codes(16 * 8 * 9, -127, 127, 0.0, 3));
  const std::vector<int64_t> x(8 * 36, 0), pad(8, 0);
  std::vector<int64_t> acc(static_cast<size_t>(16 * g.plane()), 7);
  weights.sums(x.data(), pad.data(), acc.data());
  EXPECT_EQ(acc, std::vector<int64_t>(acc.size(), 0));
}

std::vector<int64_t> reference_linear(int64_t in, int64_t out, const std::vector<int64_t>& w,
                                      const std::vector<int64_t>& x, int64_t rows) {
  std::vector<int64_t> acc(static_cast<size_t>(rows * out), 0);
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t o = 0; o < out; ++o)
      for (int64_t k = 0; k < in; ++k)
        acc[static_cast<size_t>(r * out + o)] +=
            x[static_cast<size_t>(r * in + k)] * w[static_cast<size_t>(o * in + k)];
  return acc;
}

TEST(FixedLinearSums, EqualTheDefinitionForSpikesCountsAndWideCodes) {
  const int64_t big = int64_t{1} << 40;
  struct Case {
    int64_t in, out, rows, lo, hi;
    double zero;
    int64_t weight_max;
  };
  // Rows and outputs not multiples of the kernel's blocks (8 rows, panels of 256 columns, 64
  // int32 or 32 int64 columns in registers); 600 outputs span three panels.
  const Case cases[] = {{64, 600, 19, 0, 1, 0.85, 127},  {40, 33, 3, 0, 4, 0.5, 127},
                        {17, 300, 9, 0, 1, 0.9, 127},    {24, 20, 5, -2000, 2000, 0.0, 127},
                        {16, 12, 4, -big, big, 0.3, 127}, {16, 12, 4, 0, 4, 0.3, big},
                        {16, 40, 4, -big, big, 0.3, 127},  // int64: 32 columns and 8 more
                        {8, 5, 1, 0, 0, 0.0, 127},
                        {512, 700, 21, 0, 1, 0.8, 127}};  // pooled: over 2^20 multiply-adds
  for (const Case& k : cases) {
    const std::vector<int64_t> w = random_codes(static_cast<size_t>(k.in * k.out), -k.weight_max,
                                                k.weight_max, 0.1, 5);
    const std::vector<int64_t> x =
        random_codes(static_cast<size_t>(k.rows * k.in), k.lo, k.hi, k.zero, 6);
    const std::vector<double> stored(w.begin(), w.end());  // a parameter's integers as doubles
    const FixedLinearWeights weights(k.in, k.out, stored.data());
    std::vector<int64_t> acc(static_cast<size_t>(k.rows * k.out), -1);
    weights.sums(x.data(), k.rows, acc.data());
    EXPECT_EQ(acc, reference_linear(k.in, k.out, w, x, k.rows)) << k.in << "x" << k.out;
  }
}

TEST(FixedLinearSums, WeightsThatAreNotInt64IntegersAreReported) {
  const double beyond = 0x1p63, wide = 0x1p40;
  for (double odd : {0.5, -3.25, beyond, -beyond * 2, std::nan("")}) {
    const std::vector<double> w = {1, 2, 3, odd, 5, 6};
    EXPECT_FALSE(FixedLinearWeights(3, 2, w.data()).integers()) << odd;
  }
  for (double fine : {0.0, -7.0, wide, -beyond}) {
    const std::vector<double> w = {1, 2, 3, fine, 5, 6};
    EXPECT_TRUE(FixedLinearWeights(3, 2, w.data()).integers()) << fine;
  }
}

TEST(FixedSums, Int32AccumulationOnlyWhenTheLargestPartialSumFits) {
  using ir::kernels::fits_int32_sums;
  const int64_t max32 = std::numeric_limits<int32_t>::max();
  EXPECT_TRUE(fits_int32_sums(576, 127, 4));
  EXPECT_TRUE(fits_int32_sums(1, static_cast<uint64_t>(max32), 1));
  EXPECT_FALSE(fits_int32_sums(2, static_cast<uint64_t>(max32), 1));
  EXPECT_FALSE(fits_int32_sums(1, uint64_t{1} << 31, 1));
  EXPECT_TRUE(fits_int32_sums(1 << 16, 1 << 7, (1 << 8) - 1));
  EXPECT_FALSE(fits_int32_sums(1 << 16, 1 << 7, 1 << 8));
}

}  // namespace
