#include "compiler/frontend/safetensors_element_codec.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <limits>

namespace frontend {
namespace {

// A binary floating-point format narrower than double, described by its field widths, so F16
// and BF16 share one decoder and one encoder.
struct NarrowFloat {
  int mantissa_bits;
  int exponent_bits;

  int bias() const { return (1 << (exponent_bits - 1)) - 1; }
  int min_normal_exponent() const { return 1 - bias(); }
  int max_exponent() const { return bias(); }
  uint32_t exponent_all_ones() const { return (1u << exponent_bits) - 1; }
};

constexpr NarrowFloat kF16{10, 5};
constexpr NarrowFloat kBF16{7, 8};

double decode_narrow(uint32_t bits, NarrowFloat format) {
  const uint32_t mantissa = bits & ((1u << format.mantissa_bits) - 1);
  const uint32_t exponent = (bits >> format.mantissa_bits) & format.exponent_all_ones();
  const bool negative = (bits >> (format.mantissa_bits + format.exponent_bits)) & 1u;
  double magnitude;
  if (exponent == format.exponent_all_ones()) {
    magnitude = mantissa == 0 ? std::numeric_limits<double>::infinity()
                              : std::numeric_limits<double>::quiet_NaN();
  } else if (exponent == 0) {
    // Subnormal: no implicit leading one, fixed exponent.
    magnitude = std::ldexp(static_cast<double>(mantissa),
                           format.min_normal_exponent() - format.mantissa_bits);
  } else {
    magnitude = std::ldexp(static_cast<double>(mantissa | (1u << format.mantissa_bits)),
                           static_cast<int>(exponent) - format.bias() - format.mantissa_bits);
  }
  return negative ? -magnitude : magnitude;
}

// Rounds once, directly from double (going through float first would round twice and could
// miss ties). std::nearbyint rounds half to even in the default rounding mode, and every
// ldexp here is exact because it only rescales a double well inside its range.
uint32_t encode_narrow(double value, NarrowFloat format) {
  const uint32_t sign = std::signbit(value) ? 1u << (format.mantissa_bits + format.exponent_bits) : 0u;
  const uint32_t inf_bits = format.exponent_all_ones() << format.mantissa_bits;
  if (std::isnan(value)) return sign | inf_bits | (1u << (format.mantissa_bits - 1));
  const double magnitude = std::fabs(value);
  if (std::isinf(magnitude)) return sign | inf_bits;
  if (magnitude == 0.0) return sign;

  int exponent = std::ilogb(magnitude);
  if (exponent < format.min_normal_exponent()) {
    // Subnormal range: count units of the smallest subnormal. Rounding up to 2^mantissa_bits
    // units lands exactly on the bit pattern of the smallest normal number.
    const double units = std::nearbyint(
        std::ldexp(magnitude, format.mantissa_bits - format.min_normal_exponent()));
    return sign | static_cast<uint32_t>(units);
  }
  double significand = std::nearbyint(std::ldexp(magnitude, format.mantissa_bits - exponent));
  if (significand == std::ldexp(1.0, format.mantissa_bits + 1)) {  // rounded up to the next binade
    significand /= 2;
    exponent += 1;
  }
  if (exponent > format.max_exponent()) return sign | inf_bits;
  const uint32_t biased = static_cast<uint32_t>(exponent + format.bias());
  return sign | (biased << format.mantissa_bits) |
         (static_cast<uint32_t>(significand) - (1u << format.mantissa_bits));
}

uint64_t load_le(const unsigned char* bytes, int count) {
  uint64_t v = 0;
  for (int i = count - 1; i >= 0; --i) v = (v << 8) | bytes[i];
  return v;
}

void store_le(uint64_t v, int count, unsigned char* out) {
  for (int i = 0; i < count; ++i) out[i] = static_cast<unsigned char>(v >> (8 * i));
}

// Checks that `value` is an integer within [lo, hi]; both bounds are exact doubles
// (hi_exclusive for I64, whose maximum 2^63 - 1 is not).
std::string integer_problem(double value, double lo, double hi, bool hi_exclusive,
                            const char* range_text, ir::DType dtype) {
  if (!std::isfinite(value) || value != std::trunc(value))
    return std::string("is not an integer; round the values or store the tensor as F32 or F64");
  if (value < lo || (hi_exclusive ? value >= hi : value > hi))
    return fmt::format("is outside the {} range {}; store the tensor with a wider dtype",
                       ir::dtype_name(dtype), range_text);
  return {};
}

}  // namespace

std::optional<ir::DType> dtype_from_safetensors_name(const std::string& name) {
  for (ir::DType d : {ir::DType::f16, ir::DType::bf16, ir::DType::f32, ir::DType::f64,
                      ir::DType::u8, ir::DType::i8, ir::DType::i32, ir::DType::i64})
    if (name == ir::dtype_name(d)) return d;
  return std::nullopt;
}

double decode_f16(uint16_t bits) { return decode_narrow(bits, kF16); }
double decode_bf16(uint16_t bits) { return decode_narrow(bits, kBF16); }
uint16_t encode_f16(double value) { return static_cast<uint16_t>(encode_narrow(value, kF16)); }
uint16_t encode_bf16(double value) { return static_cast<uint16_t>(encode_narrow(value, kBF16)); }

std::optional<double> decode_element(ir::DType dtype, const unsigned char* bytes) {
  switch (dtype) {
    case ir::DType::f16: return decode_f16(static_cast<uint16_t>(load_le(bytes, 2)));
    case ir::DType::bf16: return decode_bf16(static_cast<uint16_t>(load_le(bytes, 2)));
    case ir::DType::f32: {
      const auto bits = static_cast<uint32_t>(load_le(bytes, 4));
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return static_cast<double>(f);
    }
    case ir::DType::f64: {
      const uint64_t bits = load_le(bytes, 8);
      double d;
      std::memcpy(&d, &bits, sizeof d);
      return d;
    }
    case ir::DType::u8: return static_cast<double>(bytes[0]);
    case ir::DType::i8: return static_cast<double>(static_cast<int8_t>(bytes[0]));
    case ir::DType::i32: return static_cast<double>(static_cast<int32_t>(load_le(bytes, 4)));
    case ir::DType::i64: {
      const auto v = static_cast<int64_t>(load_le(bytes, 8));
      constexpr int64_t kExactLimit = int64_t{1} << 53;  // every integer up to here is a double
      if (v >= -kExactLimit && v <= kExactLimit) return static_cast<double>(v);
      const double d = static_cast<double>(v);
      // |d| <= 2^63 here; d == 2^63 (rounded up from near INT64_MAX) is not an int64.
      if (d >= 9223372036854775808.0 || static_cast<int64_t>(d) != v) return std::nullopt;
      return d;
    }
  }
  return std::nullopt;
}

std::string encode_element(ir::DType dtype, double value, unsigned char* out) {
  switch (dtype) {
    case ir::DType::f16:
    case ir::DType::bf16: {
      const uint16_t bits = dtype == ir::DType::f16 ? encode_f16(value) : encode_bf16(value);
      const double stored = dtype == ir::DType::f16 ? decode_f16(bits) : decode_bf16(bits);
      if (std::isfinite(value) && std::isinf(stored))
        return fmt::format("is beyond the largest finite {} value {}; store the tensor as F32",
                           ir::dtype_name(dtype),
                           dtype == ir::DType::f16 ? decode_f16(0x7BFF) : decode_bf16(0x7F7F));
      store_le(bits, 2, out);
      return {};
    }
    case ir::DType::f32: {
      const auto f = static_cast<float>(value);
      if (std::isfinite(value) && std::isinf(f))
        return fmt::format("is beyond the largest finite F32 value {}; store the tensor as F64",
                           std::numeric_limits<float>::max());
      uint32_t bits;
      std::memcpy(&bits, &f, sizeof bits);
      store_le(bits, 4, out);
      return {};
    }
    case ir::DType::f64: {
      uint64_t bits;
      std::memcpy(&bits, &value, sizeof bits);
      store_le(bits, 8, out);
      return {};
    }
    case ir::DType::u8: {
      std::string problem = integer_problem(value, 0, 255, false, "[0, 255]", dtype);
      if (problem.empty()) out[0] = static_cast<unsigned char>(value);
      return problem;
    }
    case ir::DType::i8: {
      std::string problem = integer_problem(value, -128, 127, false, "[-128, 127]", dtype);
      if (problem.empty()) out[0] = static_cast<unsigned char>(static_cast<int8_t>(value));
      return problem;
    }
    case ir::DType::i32: {
      std::string problem = integer_problem(value, -2147483648.0, 2147483647.0, false,
                                            "[-2147483648, 2147483647]", dtype);
      if (problem.empty())
        store_le(static_cast<uint32_t>(static_cast<int32_t>(value)), 4, out);
      return problem;
    }
    case ir::DType::i64: {
      std::string problem = integer_problem(value, -9223372036854775808.0, 9223372036854775808.0,
                                            true, "[-2^63, 2^63 - 1]", dtype);
      if (problem.empty()) store_le(static_cast<uint64_t>(static_cast<int64_t>(value)), 8, out);
      return problem;
    }
  }
  return "has a dtype neurotile cannot write";
}

}  // namespace frontend
