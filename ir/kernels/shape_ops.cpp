#include "ir/kernels/shape_ops.h"

#include <algorithm>
#include <limits>

namespace ir::kernels {
namespace {

// Fills run.output with `shape` and, per execution t, fill(t, out) (out sized to the shape).
template <class Fill>
void copy_steps(NodeRun& run, Shape shape, Fill&& fill) {
  const auto n = static_cast<size_t>(numel(shape));
  run.output.shape = std::move(shape);
  run.output.steps.assign(static_cast<size_t>(run.steps()), std::vector<double>(n));
  for (int64_t t = 0; t < run.steps(); ++t) fill(t, run.output.steps[static_cast<size_t>(t)]);
}

// Products of the dimensions before and after `axis`.
std::pair<int64_t, int64_t> outer_inner(const Shape& s, size_t axis) {
  int64_t outer = 1, inner = 1;
  for (size_t i = 0; i < axis; ++i) outer *= s[i];
  for (size_t i = axis + 1; i < s.size(); ++i) inner *= s[i];
  return {outer, inner};
}

}  // namespace

void run_constant(NodeRun& run) {
  run.expect_inputs(0, 0);
  const Tensor& value = run.param("value");
  if (run.timed) {
    // A timed constant holds step t at index t of its leading axis.
    if (value.shape.empty() || value.shape[0] != run.graph.timesteps)
      throw Error("timed constant parameter " + shape_string(value.shape) +
                  " needs a leading axis of T = " + std::to_string(run.graph.timesteps));
    const Shape step_shape(value.shape.begin() + 1, value.shape.end());
    const auto n = static_cast<size_t>(numel(step_shape));
    with_scalar(run.precision, [&]<class S>() {
      const Array<S> v(value.data);
      for_each_step<S>(run, step_shape, [&](int64_t t, S* y) {
        const S* first = v.data() + static_cast<size_t>(t) * n;
        std::copy(first, first + n, y);
      });
    });
    return;
  }
  with_scalar(run.precision, [&]<class S>() {
    for_each_step<S>(run, value.shape, [&](int64_t, S* y) {
      const Array<S> v(value.data);
      std::copy(v.data(), v.data() + v.size(), y);
    });
  });
}

void run_concat(NodeRun& run) {
  run.expect_inputs(1, std::numeric_limits<size_t>::max());
  const Shape& first = run.input(0).shape;
  if (first.empty()) throw Error("input is a scalar; concat needs an axis to join along");
  const auto axis =
      static_cast<size_t>(resolve_axis(run.node.attrs.get_int("axis"), first.size(), "the inputs"));
  Shape out_shape = first;
  out_shape[axis] = 0;
  for (size_t i = 0; i < run.inputs.size(); ++i) {
    Shape s = run.input(i).shape;
    if (s.size() != first.size())
      throw Error("input '" + run.input_value(i).name + "' " + shape_string(s) +
                  " has another rank than '" + run.input_value(0).name + "' " +
                  shape_string(first));
    out_shape[axis] += s[axis];
    s[axis] = first[axis];
    if (s != first)
      throw Error("input '" + run.input_value(i).name + "' " + shape_string(run.input(i).shape) +
                  " differs from '" + run.input_value(0).name + "' " + shape_string(first) +
                  " outside axis " + std::to_string(axis));
  }
  const int64_t outer = outer_inner(first, axis).first;
  copy_steps(run, out_shape, [&](int64_t t, std::vector<double>& y) {
    auto dst = y.begin();
    for (int64_t o = 0; o < outer; ++o)
      for (const Trace* in : run.inputs) {
        const int64_t chunk = in->shape[axis] * outer_inner(in->shape, axis).second;
        const auto src = in->at(t).begin() + o * chunk;
        dst = std::copy(src, src + chunk, dst);
      }
  });
}

void run_slice(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  if (xs.empty()) throw Error("input is a scalar; slice needs an axis");
  const auto axis =
      static_cast<size_t>(resolve_axis(run.node.attrs.get_int("axis"), xs.size(), "the input"));
  const int64_t start = run.node.attrs.get_int("start");
  const int64_t length = run.node.attrs.get_int("length");
  if (start < 0 || length < 0 || start + length > xs[axis])
    throw Error("slice [" + std::to_string(start) + ", " + std::to_string(start + length) +
                ") does not fit axis " + std::to_string(axis) + " of " + shape_string(xs) +
                " (size " + std::to_string(xs[axis]) + ")");
  Shape out_shape = xs;
  out_shape[axis] = length;
  // Plain variables, not a structured binding: the lambda below captures them (clang 14 cannot
  // capture structured bindings).
  const std::pair<int64_t, int64_t> outer_and_inner = outer_inner(xs, axis);
  const int64_t outer = outer_and_inner.first, inner = outer_and_inner.second;
  copy_steps(run, out_shape, [&](int64_t t, std::vector<double>& y) {
    const std::vector<double>& x = run.input(0).at(t);
    for (int64_t o = 0; o < outer; ++o) {
      const auto src = x.begin() + (o * xs[axis] + start) * inner;
      std::copy(src, src + length * inner, y.begin() + o * length * inner);
    }
  });
}

void run_reshape(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  const std::vector<int64_t>& target = run.node.attrs.get_ints("shape");
  Shape out_shape(target.begin(), target.end());
  for (int64_t d : out_shape)
    if (d < 0) throw Error("shape " + shape_string(out_shape) + " has a negative dimension");
  if (numel(out_shape) != numel(xs))
    throw Error("cannot reshape " + shape_string(xs) + " (" + std::to_string(numel(xs)) +
                " elements) to " + shape_string(out_shape) + " (" +
                std::to_string(numel(out_shape)) + " elements)");
  copy_steps(run, out_shape,
             [&](int64_t t, std::vector<double>& y) { y = run.input(0).at(t); });
}

void run_transpose(NodeRun& run) {
  run.expect_inputs(1, 1);
  const Shape& xs = run.input(0).shape;
  const std::vector<int64_t>& perm = run.node.attrs.get_ints("perm");
  const size_t rank = xs.size();
  std::vector<bool> seen(rank, false);
  bool valid = perm.size() == rank;
  for (int64_t p : perm) {
    if (!valid || p < 0 || p >= static_cast<int64_t>(rank) || seen[static_cast<size_t>(p)]) {
      valid = false;
      break;
    }
    seen[static_cast<size_t>(p)] = true;
  }
  if (!valid)
    throw Error("perm " + shape_string(Shape(perm.begin(), perm.end())) +
                " is not a permutation of the " + std::to_string(rank) + " axes of " +
                shape_string(xs));
  Shape out_shape(rank);
  for (size_t i = 0; i < rank; ++i) out_shape[i] = xs[static_cast<size_t>(perm[i])];
  // Input strides, read in output-axis order.
  std::vector<int64_t> in_stride(rank, 1), stride(rank);
  for (size_t i = rank; i-- > 1;) in_stride[i - 1] = in_stride[i] * xs[i];
  for (size_t i = 0; i < rank; ++i) stride[i] = in_stride[static_cast<size_t>(perm[i])];
  copy_steps(run, out_shape, [&](int64_t t, std::vector<double>& y) {
    const std::vector<double>& x = run.input(0).at(t);
    std::vector<int64_t> index(rank, 0);
    int64_t offset = 0;
    for (double& out : y) {
      out = x[static_cast<size_t>(offset)];
      // Advance the output index like an odometer, keeping the input offset in step.
      for (size_t i = rank; i-- > 0;) {
        offset += stride[i];
        if (++index[i] < out_shape[i]) break;
        offset -= stride[i] * out_shape[i];
        index[i] = 0;
      }
    }
  });
}

}  // namespace ir::kernels
