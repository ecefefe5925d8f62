// A parameter left in the binary's storage (runtime/tensor_storage.h): its shape, dtype and the
// little-endian element bytes inside the program's BinaryImage. A program loaded with
// LoadOptions::keep_synaptic_weights_stored holds its integer synapse weights this way, in their
// stored width (8-bit codes in one byte each), instead of as doubles in ir::Graph::params.
#pragma once

#include <cstdint>
#include <cstring>
#include <string_view>

#include "ir/tensor.h"

namespace runtime {

struct StoredTensor {
  ir::Shape shape;
  ir::DType dtype = ir::DType::i8;  // one of the integer dtypes (is_storable_integer)
  std::string_view bytes;           // numel(shape) x dtype_bytes(dtype)

  int64_t numel() const { return ir::numel(shape); }
  // Element i as an integer.
  int64_t code(size_t i) const {
    switch (dtype) {
      case ir::DType::u8: return static_cast<uint8_t>(bytes[i]);
      case ir::DType::i8: return static_cast<int8_t>(bytes[i]);
      case ir::DType::i32: {
        uint32_t bits = 0;
        std::memcpy(&bits, bytes.data() + 4 * i, 4);  // x86-64 and the format: little-endian
        return static_cast<int32_t>(bits);
      }
      default: {
        uint64_t bits = 0;
        std::memcpy(&bits, bytes.data() + 8 * i, 8);
        return static_cast<int64_t>(bits);
      }
    }
  }
};

// The dtypes a parameter may stay stored in: integer codes, finite by construction.
inline bool is_storable_integer(ir::DType dtype) {
  return dtype == ir::DType::u8 || dtype == ir::DType::i8 || dtype == ir::DType::i32 ||
         dtype == ir::DType::i64;
}

}  // namespace runtime
