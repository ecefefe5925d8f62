// Dense tensors: the parameters of a graph and the values the interpreter computes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace ir {

// The element type a tensor was stored with. In memory every parameter is held as double, which
// represents every supported storage type exactly, so a float32 checkpoint round-trips bit for bit.
enum class DType { f16, bf16, f32, f64, u8, i8, i32, i64 };

const char* dtype_name(DType dtype);
// Size in bytes of one element in storage.
int64_t dtype_bytes(DType dtype);

using Shape = std::vector<int64_t>;

int64_t numel(const Shape& shape);
// "[32, 3, 7, 7]"
std::string shape_string(const Shape& shape);

struct Tensor {
  Shape shape;
  DType dtype = DType::f32;
  std::vector<double> data;  // row-major, numel(shape) entries

  int64_t numel() const { return ir::numel(shape); }
};

// A tensor of the given shape filled with `fill`.
Tensor make_tensor(Shape shape, double fill = 0.0, DType dtype = DType::f32);

}  // namespace ir
