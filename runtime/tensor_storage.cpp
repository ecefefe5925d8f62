#include "runtime/tensor_storage.h"

#include <bit>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "ir/error.h"

namespace runtime {
namespace {

void put_le(char* out, uint64_t bits, int bytes) {
  for (int i = 0; i < bytes; ++i) out[i] = static_cast<char>((bits >> (8 * i)) & 0xff);
}

uint64_t get_le(const char* in, int bytes) {
  uint64_t bits = 0;
  for (int i = 0; i < bytes; ++i) bits |= uint64_t{static_cast<unsigned char>(in[i])} << (8 * i);
  return bits;
}

bool is_integer_in(double v, double lowest, double highest) {
  return v >= lowest && v <= highest && std::floor(v) == v;
}

// IEEE binary16 bits of `v`, or false when `v` is not a binary16 number.
bool half_bits(double v, uint64_t& bits) {
  const uint64_t sign = std::signbit(v) ? 0x8000u : 0u;
  const double a = std::abs(v);
  if (a == 0) {
    bits = sign;
    return true;
  }
  int e = 0;
  const double m = std::frexp(a, &e);  // a = m 2^e, m in [0.5, 1)
  const int exponent = e - 1;          // a = (2m) 2^exponent, 2m in [1, 2)
  if (exponent > 15) return false;
  if (exponent >= -14) {
    const double fraction = (2 * m - 1) * 1024;  // exact: power-of-two scaling of [0, 1)
    if (std::floor(fraction) != fraction) return false;
    bits = sign | (static_cast<uint64_t>(exponent + 15) << 10) | static_cast<uint64_t>(fraction);
    return true;
  }
  const double fraction = std::ldexp(a, 24);  // subnormal: a = fraction 2^-24
  if (std::floor(fraction) != fraction || fraction >= 1024) return false;
  bits = sign | static_cast<uint64_t>(fraction);
  return true;
}

double half_value(uint64_t bits) {
  const int exponent = static_cast<int>((bits >> 10) & 31);
  const auto fraction = static_cast<double>(bits & 1023);
  double a = 0;
  if (exponent == 0) a = std::ldexp(fraction, -24);
  else if (exponent == 31) a = fraction == 0 ? INFINITY : NAN;
  else a = std::ldexp(1024 + fraction, exponent - 25);
  return (bits & 0x8000) ? -a : a;
}

// The storage bits of `v` in `dtype`, or false when the dtype cannot hold `v` exactly.
bool storage_bits(double v, ir::DType dtype, uint64_t& bits) {
  switch (dtype) {
    case ir::DType::f64: bits = std::bit_cast<uint64_t>(v); return true;
    case ir::DType::f32: {
      if (std::abs(v) > FLT_MAX) return false;
      const auto f = static_cast<float>(v);
      bits = std::bit_cast<uint32_t>(f);
      return static_cast<double>(f) == v;
    }
    case ir::DType::bf16: {
      if (std::abs(v) > FLT_MAX) return false;
      const auto f = static_cast<float>(v);
      const uint32_t word = std::bit_cast<uint32_t>(f);
      bits = word >> 16;
      return static_cast<double>(f) == v && (word & 0xffffu) == 0;
    }
    case ir::DType::f16: return half_bits(v, bits);
    case ir::DType::u8:
      if (!is_integer_in(v, 0, 255)) return false;
      bits = static_cast<uint64_t>(v);
      return true;
    case ir::DType::i8:
      if (!is_integer_in(v, -128, 127)) return false;
      bits = static_cast<uint64_t>(static_cast<int64_t>(v)) & 0xffu;
      return true;
    case ir::DType::i32:
      if (!is_integer_in(v, -2147483648.0, 2147483647.0)) return false;
      bits = static_cast<uint64_t>(static_cast<int64_t>(v)) & 0xffffffffu;
      return true;
    case ir::DType::i64:
      // [-2^63, 2^63): every double in it converts without overflow.
      if (!is_integer_in(v, -9223372036854775808.0, 9223372036854774784.0)) return false;
      bits = static_cast<uint64_t>(static_cast<int64_t>(v));
      return true;
  }
  return false;
}

double storage_value(uint64_t bits, ir::DType dtype) {
  switch (dtype) {
    case ir::DType::f64: return std::bit_cast<double>(bits);
    case ir::DType::f32: return std::bit_cast<float>(static_cast<uint32_t>(bits));
    case ir::DType::bf16: return std::bit_cast<float>(static_cast<uint32_t>(bits << 16));
    case ir::DType::f16: return half_value(bits);
    case ir::DType::u8: return static_cast<double>(bits);
    case ir::DType::i8: return static_cast<double>(static_cast<int8_t>(bits));
    case ir::DType::i32: return static_cast<double>(static_cast<int32_t>(bits));
    case ir::DType::i64: return static_cast<double>(static_cast<int64_t>(bits));
  }
  return 0;
}

std::string number(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

}  // namespace

void encode_elements(const ir::Tensor& tensor, const std::string& key, char* out) {
  const int bytes = static_cast<int>(ir::dtype_bytes(tensor.dtype));
  for (size_t i = 0; i < tensor.data.size(); ++i) {
    const double v = tensor.data[i];
    uint64_t bits = 0;
    if (!std::isfinite(v))
      throw ir::Error("param '" + key + "' element " + std::to_string(i) + " is " + number(v) +
                      ": a binary holds finite parameters only");
    if (!storage_bits(v, tensor.dtype, bits))
      throw ir::Error("param '" + key + "' is stored as " + ir::dtype_name(tensor.dtype) +
                      " but element " + std::to_string(i) + " is " + number(v) + ", which " +
                      ir::dtype_name(tensor.dtype) +
                      " cannot hold exactly; give the tensor a dtype that holds its values (F64)");
    put_le(out + i * static_cast<size_t>(bytes), bits, bytes);
  }
}

std::vector<double> decode_elements(std::string_view bytes, ir::DType dtype, uint64_t count,
                                    const std::string& key) {
  const auto size = static_cast<uint64_t>(ir::dtype_bytes(dtype));
  if (size == 0 || bytes.size() / size != count || bytes.size() % size != 0)
    throw ir::Error("param '" + key + "': " + std::to_string(bytes.size()) + " bytes do not hold " +
                    std::to_string(count) + " " + ir::dtype_name(dtype) + " elements");
  std::vector<double> data(static_cast<size_t>(count));
  if (dtype == ir::DType::f32 && std::endian::native == std::endian::little) {
    // The common float tables (embeddings): a straight widening pass, the finiteness of all
    // elements checked at once; a non-finite one is found and named by the loop below.
    bool finite = true;
    for (size_t i = 0; i < data.size(); ++i) {
      float f;
      std::memcpy(&f, bytes.data() + i * 4, 4);
      finite &= std::abs(f) <= std::numeric_limits<float>::max();
      data[i] = f;
    }
    if (finite) return data;
  }
  for (size_t i = 0; i < data.size(); ++i) {
    data[i] = storage_value(get_le(bytes.data() + i * size, static_cast<int>(size)), dtype);
    if (!std::isfinite(data[i]))
      throw ir::Error("param '" + key + "' element " + std::to_string(i) + " is " +
                      number(data[i]) + ": a binary holds finite parameters only");
  }
  return data;
}

}  // namespace runtime
