#include "compiler/frontend/safetensors_element_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>

namespace {

using frontend::decode_bf16;
using frontend::decode_f16;
using frontend::encode_bf16;
using frontend::encode_f16;

bool is_nan_pattern(uint16_t bits, int mantissa_bits) {
  const uint32_t exp_mask = (0x7FFFu >> mantissa_bits) << mantissa_bits;
  return (bits & exp_mask) == exp_mask && (bits & ((1u << mantissa_bits) - 1)) != 0;
}

double f32_bits_to_double(uint32_t bits) {
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}

uint64_t double_bits(double d) {
  uint64_t b;
  std::memcpy(&b, &d, sizeof b);
  return b;
}

TEST(Float16Codec, DecodeMatchesTheCompilersFloat16ForEveryBitPattern) {
#ifdef __FLT16_MAX__
  for (uint32_t bits = 0; bits <= 0xFFFF; ++bits) {
    const auto b16 = static_cast<uint16_t>(bits);
    _Float16 h;
    std::memcpy(&h, &b16, sizeof h);
    const double expected = static_cast<double>(h);
    const double got = decode_f16(b16);
    if (std::isnan(expected)) {
      EXPECT_TRUE(std::isnan(got)) << std::hex << bits;
      EXPECT_EQ(std::signbit(got), std::signbit(expected)) << std::hex << bits;
    } else {
      EXPECT_EQ(double_bits(got), double_bits(expected)) << std::hex << bits;
    }
  }
#else
  GTEST_SKIP() << "this compiler has no _Float16 to compare against";
#endif
}

TEST(Float16Codec, EncodeRoundsLikeTheCompilersDoubleToFloat16Conversion) {
#ifdef __FLT16_MAX__
  auto reference = [](double v) {
    const _Float16 h = static_cast<_Float16>(v);
    uint16_t b;
    std::memcpy(&b, &h, sizeof b);
    return b;
  };
  std::vector<double> probes;
  for (uint32_t bits = 0; bits < 0xFFFF; ++bits) {
    const double a = decode_f16(static_cast<uint16_t>(bits));
    const double b = decode_f16(static_cast<uint16_t>(bits + 1));
    if (!std::isfinite(a) || !std::isfinite(b) || std::signbit(a) != std::signbit(b)) continue;
    const double mid = (a + b) / 2;  // exact: both are short binary fractions
    probes.insert(probes.end(), {a, mid, std::nextafter(mid, a), std::nextafter(mid, b)});
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-30, 17);
  for (int i = 0; i < 20000; ++i) probes.push_back((i % 2 ? -1 : 1) * std::exp2(exponent(rng)));
  for (double v : probes) {
    if (std::fabs(v) >= 65520.0) continue;  // overflow is covered below
    ASSERT_EQ(encode_f16(v), reference(v)) << std::hexfloat << v;
  }
#else
  GTEST_SKIP() << "this compiler has no _Float16 to compare against";
#endif
}

TEST(Float16Codec, EveryNonNanPatternSurvivesDecodeThenEncode) {
  for (uint32_t bits = 0; bits <= 0xFFFF; ++bits) {
    const auto b = static_cast<uint16_t>(bits);
    if (is_nan_pattern(b, 10)) {
      EXPECT_TRUE(is_nan_pattern(encode_f16(decode_f16(b)), 10));
      continue;
    }
    EXPECT_EQ(encode_f16(decode_f16(b)), b) << std::hex << bits;
  }
}

TEST(Float16Codec, SpecialValuesDecodeToTheirIeeeMeaning) {
  EXPECT_EQ(decode_f16(0x0001), std::ldexp(1.0, -24));                  // smallest subnormal
  EXPECT_EQ(decode_f16(0x03FF), std::ldexp(1023.0, -24));               // largest subnormal
  EXPECT_EQ(decode_f16(0x0400), std::ldexp(1.0, -14));                  // smallest normal
  EXPECT_EQ(decode_f16(0x7BFF), 65504.0);                               // largest finite
  EXPECT_EQ(decode_f16(0x3C00), 1.0);
  EXPECT_EQ(decode_f16(0xC000), -2.0);
  EXPECT_EQ(decode_f16(0x7C00), std::numeric_limits<double>::infinity());
  EXPECT_EQ(decode_f16(0xFC00), -std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(decode_f16(0x7E00)));
  EXPECT_TRUE(std::isnan(decode_f16(0x7C01)));  // signalling-NaN pattern is still NaN
  EXPECT_TRUE(std::signbit(decode_f16(0x8000)));
  EXPECT_EQ(decode_f16(0x8000), 0.0);
}

TEST(Float16Codec, FiniteValuesBeyondTheRangeRoundToInfinityAtTheIeeeThreshold) {
  EXPECT_EQ(encode_f16(65519.99), 0x7BFF);  // below the midpoint to 2^16: rounds down to 65504
  EXPECT_EQ(encode_f16(65520.0), 0x7C00);   // the midpoint ties to even, which is infinity
  EXPECT_EQ(encode_f16(-1e300), 0xFC00);
  EXPECT_EQ(encode_f16(std::ldexp(1.0, -25)), 0x0000);        // tie to even: 0
  EXPECT_EQ(encode_f16(std::ldexp(3.0, -25)), 0x0002);        // tie to even: 2 units
  EXPECT_EQ(encode_f16(std::nextafter(std::ldexp(1.0, -25), 1.0)), 0x0001);
  EXPECT_EQ(encode_f16(-std::numeric_limits<double>::denorm_min()), 0x8000);
}

TEST(Bfloat16Codec, DecodeEqualsFloat32WithTheSameUpperSixteenBitsForEveryPattern) {
  for (uint32_t bits = 0; bits <= 0xFFFF; ++bits) {
    const double expected = f32_bits_to_double(bits << 16);
    const double got = decode_bf16(static_cast<uint16_t>(bits));
    if (std::isnan(expected)) {
      EXPECT_TRUE(std::isnan(got)) << std::hex << bits;
      EXPECT_EQ(std::signbit(got), std::signbit(expected));
    } else {
      EXPECT_EQ(double_bits(got), double_bits(expected)) << std::hex << bits;
    }
  }
}

TEST(Bfloat16Codec, EncodeRoundsToTheNearestValueWithTiesToEven) {
  for (uint32_t bits = 0; bits < 0xFFFF; ++bits) {
    const auto lo = static_cast<uint16_t>(bits), hi = static_cast<uint16_t>(bits + 1);
    const double a = decode_bf16(lo), b = decode_bf16(hi);
    if (is_nan_pattern(lo, 7) || is_nan_pattern(hi, 7)) continue;
    if (std::isinf(a) || std::signbit(a) != std::signbit(b)) continue;
    EXPECT_EQ(encode_bf16(a), lo);
    if (std::isinf(b)) continue;
    const double mid = (a + b) / 2;
    EXPECT_EQ(encode_bf16(mid), (lo & 1) ? hi : lo) << std::hex << bits;
    EXPECT_EQ(encode_bf16(std::nextafter(mid, a)), lo) << std::hex << bits;
    EXPECT_EQ(encode_bf16(std::nextafter(mid, b)), hi) << std::hex << bits;
  }
  EXPECT_EQ(encode_bf16(std::numeric_limits<double>::max()), 0x7F80);
  EXPECT_EQ(encode_bf16(-std::numeric_limits<double>::infinity()), 0xFF80);
  EXPECT_TRUE(is_nan_pattern(encode_bf16(std::nan("")), 7));
  EXPECT_EQ(encode_bf16(-0.0), 0x8000);
}

TEST(ElementCodec, IntegerDtypesRejectFractionsAndOutOfRangeValuesWithAReason) {
  unsigned char out[8];
  using ir::DType;
  EXPECT_NE(frontend::encode_element(DType::i32, 0.5, out).find("not an integer"), std::string::npos);
  EXPECT_NE(frontend::encode_element(DType::i64, std::nan(""), out).find("not an integer"),
            std::string::npos);
  EXPECT_NE(frontend::encode_element(DType::u8, 256, out).find("U8 range [0, 255]"), std::string::npos);
  EXPECT_NE(frontend::encode_element(DType::u8, -1, out).find("U8 range"), std::string::npos);
  EXPECT_NE(frontend::encode_element(DType::i8, -129, out).find("I8 range"), std::string::npos);
  EXPECT_NE(frontend::encode_element(DType::i32, 2147483648.0, out).find("I32 range"),
            std::string::npos);
  EXPECT_NE(frontend::encode_element(DType::i64, 9223372036854775808.0, out).find("I64 range"),
            std::string::npos);
  EXPECT_EQ(frontend::encode_element(DType::i64, -9223372036854775808.0, out), "");
  EXPECT_EQ(frontend::decode_element(DType::i64, out), -9223372036854775808.0);
  EXPECT_EQ(frontend::encode_element(DType::i8, -128, out), "");
  EXPECT_EQ(out[0], 0x80);
}

TEST(ElementCodec, I64ValuesADoubleCannotHoldExactlyDecodeToNothing) {
  auto le = [](uint64_t v) {
    std::vector<unsigned char> b(8);
    for (int i = 0; i < 8; ++i) b[i] = static_cast<unsigned char>(v >> (8 * i));
    return b;
  };
  const uint64_t exact_big = uint64_t{1} << 62;
  EXPECT_EQ(frontend::decode_element(ir::DType::i64, le(exact_big).data()), std::ldexp(1.0, 62));
  EXPECT_FALSE(frontend::decode_element(ir::DType::i64, le((uint64_t{1} << 53) + 1).data()));
  EXPECT_FALSE(frontend::decode_element(ir::DType::i64, le(0x7FFFFFFFFFFFFFFFull).data()));
  EXPECT_EQ(frontend::decode_element(ir::DType::i64, le(uint64_t{1} << 53).data()),
            std::ldexp(1.0, 53));
}

TEST(ElementCodec, FloatFormatsRefuseFiniteValuesThatWouldBecomeInfinity) {
  unsigned char out[8];
  EXPECT_NE(frontend::encode_element(ir::DType::f16, 70000, out).find("largest finite F16 value 65504"),
            std::string::npos);
  EXPECT_NE(frontend::encode_element(ir::DType::bf16, 1e39, out).find("largest finite BF16"),
            std::string::npos);
  EXPECT_NE(frontend::encode_element(ir::DType::f32, 1e39, out).find("largest finite F32"),
            std::string::npos);
  EXPECT_EQ(frontend::encode_element(ir::DType::f16, std::numeric_limits<double>::infinity(), out), "");
  EXPECT_EQ(frontend::encode_element(ir::DType::f32, -std::numeric_limits<double>::infinity(), out),
            "");
}

TEST(ElementCodec, KnowsExactlyTheEightSafetensorsDtypeNames) {
  for (const char* name : {"F32", "F16", "BF16", "F64", "I8", "U8", "I32", "I64"}) {
    const auto d = frontend::dtype_from_safetensors_name(name);
    ASSERT_TRUE(d) << name;
    EXPECT_STREQ(ir::dtype_name(*d), name);
  }
  for (const char* name : {"BOOL", "F8_E4M3", "I16", "U64", "f32", "float32", ""})
    EXPECT_FALSE(frontend::dtype_from_safetensors_name(name)) << name;
}

}  // namespace
