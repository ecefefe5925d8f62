// requantize's 64-bit path against its 128-bit definition, around every boundary where the
// 64-bit path hands over (products beyond 63 bits, shifts beyond 62, ties).
#include <gtest/gtest.h>

#include <cstdint>
#include <random>

#include "ir/kernels/fixed_point.h"

namespace {

using ir::kernels::AccumulatorShifts;
using ir::kernels::requantize;
using ir::kernels::requantize_wide;
using ir::kernels::requantize_with_bias;

TEST(Requantize, SixtyFourBitPathEqualsTheWideDefinition) {
  std::mt19937_64 rng(11);
  const int64_t accs[] = {0, 1, -1, 2, -2, 3, -3, 5, -5, 1 << 20, -(1 << 20), int64_t{1} << 31,
                          -(int64_t{1} << 31), int64_t{1} << 40, -(int64_t{1} << 40),
                          INT64_MAX, INT64_MIN + 1};
  const int64_t multipliers[] = {0, 1, 3, (int64_t{1} << 30) + 7, (int64_t{1} << 31) - 1};
  for (int64_t acc : accs)
    for (int64_t m : multipliers)
      for (int64_t shift : {0, 1, 2, 17, 31, 40, 61, 62, 63, 64, 100, 126})
        for (int64_t bits : {2, 8, 24, 62})
          EXPECT_EQ(requantize(acc, m, shift, bits), requantize_wide(acc, m, shift, bits))
              << acc << " * " << m << " >> " << shift << " bits " << bits;
  std::uniform_int_distribution<int64_t> acc(-(int64_t{1} << 36), int64_t{1} << 36);
  std::uniform_int_distribution<int64_t> mult(0, (int64_t{1} << 31) - 1);
  std::uniform_int_distribution<int64_t> shift(0, 70);
  for (int i = 0; i < 20000; ++i) {
    const int64_t a = acc(rng), m = mult(rng), s = shift(rng);
    EXPECT_EQ(requantize(a, m, s, 24), requantize_wide(a, m, s, 24)) << a << " " << m << " " << s;
  }
}

TEST(Requantize, TiesRoundToEvenOnBothSidesOfZero) {
  EXPECT_EQ(requantize(5, 1, 1, 24), 2);    // 2.5
  EXPECT_EQ(requantize(7, 1, 1, 24), 4);    // 3.5
  EXPECT_EQ(requantize(-5, 1, 1, 24), -2);  // -2.5
  EXPECT_EQ(requantize(-7, 1, 1, 24), -4);  // -3.5
  EXPECT_EQ(requantize(-6, 1, 2, 24), -2);  // -1.5
  EXPECT_EQ(requantize(-5, 1, 2, 24), -1);  // -1.25
}

TEST(Requantize, WithBiasMovesTheSumOntoTheBiasGridFirst) {
  const AccumulatorShifts shifts{3, 4};
  // (10 * 16 + 9) * 5 / 2^7 = 845 / 128 = 6.6 -> 7
  EXPECT_EQ(requantize_with_bias(10, 9, 5, shifts, 24), 7);
  EXPECT_EQ(requantize_with_bias(10, 9, 5, shifts, 24),
            requantize_wide(10 * 16 + 9, 5, 7, 24));
  // Saturates to the symmetric range of `bits`.
  EXPECT_EQ(requantize_with_bias(int64_t{1} << 40, 0, 1, AccumulatorShifts{0, 0}, 8), 127);
  EXPECT_EQ(requantize_with_bias(-(int64_t{1} << 40), 0, 1, AccumulatorShifts{0, 0}, 8), -127);
}

}  // namespace
