// One tensor element of a safetensors file: its little-endian bytes <-> the double that every
// parameter is held as in memory.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "ir/tensor.h"

namespace frontend {

// The DType a safetensors "dtype" string names ("F32", "BF16", ...), or nothing for a dtype
// neurotile does not read.
std::optional<ir::DType> dtype_from_safetensors_name(const std::string& name);

// IEEE 754 binary16 (F16) and bfloat16 (BF16) bit patterns as doubles. Exact for every pattern,
// subnormals included; the exponent-all-ones patterns give +-inf and NaN (with the sign bit).
double decode_f16(uint16_t bits);
double decode_bf16(uint16_t bits);

// A double rounded to the nearest F16 / BF16 value, ties to even. +-inf and NaN are kept (NaN as
// the quiet NaN with the value's sign); a finite value too large for the format rounds to +-inf,
// as IEEE 754 specifies - callers that must not create infinities check for that.
uint16_t encode_f16(double value);
uint16_t encode_bf16(double value);

// Reads one element of `dtype` from dtype_bytes(dtype) little-endian bytes. Every stored value
// of F16, BF16, F32, F64, U8, I8 and I32 is a double exactly; an I64 beyond +-2^53 may not be, and
// then the result is nothing (the caller reports it rather than silently change the value).
std::optional<double> decode_element(ir::DType dtype, const unsigned char* bytes);

// Writes `value` as one element of `dtype` to dtype_bytes(dtype) bytes at `out`, rounding floats
// to nearest even. Returns an empty string on success, else why the value cannot be stored
// (not an integer, out of the integer range, or a finite value beyond the float format's range),
// phrased to follow "value V at flat index I ".
std::string encode_element(ir::DType dtype, double value, unsigned char* out);

}  // namespace frontend
