// Conv1d, Conv2d, SumPool2d and AvgPool2d as the IR's conv2d (docs/nir.md, "Convolutions").
// conv2d takes one stride and one symmetric padding P for both axes; NIR's per-axis padding
// (pairs, "same" with an even kernel) is expressed exactly by padding both axes with the largest
// P and widening the kernel with zero rows/columns on the sides that are padded less: output
// position o then starts at input o*s - p_before and the output size is
// floor((n + p_before + p_after - k_eff) / s) + 1 on each axis, as in NIR. Dilation d widens the
// kernel to d(k-1)+1 with zeros between taps. A Conv1d runs on [C, 1, L], its kernel height
// 2P+1 holding the taps in the middle row, so its one output row is the 1-D convolution for any
// stride. Per-axis strides sh != sw run the conv2d at g = gcd(sh, sw) and keep every (s/g)-th
// output row or column with a 0/1 selection `linear` (through a `transpose` for the rows).
#include <algorithm>
#include <cstdint>
#include <initializer_list>
#include <numeric>

#include "compiler/frontend/nir_lowering.h"
#include "ir/error.h"

namespace frontend::nir {
namespace {

struct Axis {
  int64_t n = 1;       // input size
  int64_t k = 1;       // taps
  int64_t stride = 1;
  int64_t dilation = 1;
  int64_t before = 0;  // padding before and after
  int64_t after = 0;
  int64_t effective() const { return dilation * (k - 1) + 1; }
};

// NIR padding: an int, a pair, or "same" / "valid" (a string dataset).
void read_padding(Lowering& l, std::vector<Axis*> axes, size_t first) {
  auto it = l.node().node->params.find("padding");
  if (it != l.node().node->params.end() && it->second.text) {
    const std::string& mode = *it->second.text;
    if (mode == "valid") return;
    if (mode != "same")
      l.fail("parameter 'padding' = \"" + mode + "\" is neither \"same\", \"valid\" nor a number");
    for (Axis* a : axes)
      if (a->stride != 1)
        l.fail("padding \"same\" needs stride 1 (as in PyTorch), got stride " +
               std::to_string(a->stride));
    for (Axis* a : axes) {
      const int64_t total = a->effective() - 1;
      a->before = total / 2;  // PyTorch puts the odd one after
      a->after = total - a->before;
    }
    return;
  }
  const std::vector<int64_t> p = l.pair("padding", 0);
  for (size_t i = 0; i < axes.size(); ++i) {
    const int64_t v = p[first + i];
    if (v < 0) l.fail("parameter 'padding' is negative: " + std::to_string(v));
    axes[i]->before = axes[i]->after = v;
  }
}

// Every `step`-th row (rows) or column of `x` [C, H, W], from the first: a 0/1 selection linear
// over the last axis, the rows through a transpose there and back.
ir::ValueId keep_every(Lowering& l, ir::ValueId x, int64_t step, bool rows,
                       const std::string& name) {
  ir::Attrs swap;
  swap.set("perm", std::vector<int64_t>{0, 2, 1});
  if (rows) x = l.emit(ir::Op::transpose, {x}, swap, {}, name + ".t");
  const int64_t n = l.shape(x).back(), kept = (n - 1) / step + 1;
  l.require_elements({kept, n}, std::string("its selection of every ") + std::to_string(step) +
                                    (rows ? "-th row" : "-th column"));
  ir::Tensor select = ir::make_tensor({kept, n}, 0.0, ir::DType::f64);
  for (int64_t o = 0; o < kept; ++o) select.data[static_cast<size_t>(o * n + o * step)] = 1.0;
  ir::ValueId y = l.emit(ir::Op::linear, {x}, {}, {{"weight", l.store(name + ".select", select)}},
                         rows ? name + ".kept" : name);
  if (rows) y = l.emit(ir::Op::transpose, {y}, swap, {}, name);
  return y;
}

// A kernel wider than its padded input axis has no output position.
void require_kernel_fits(const Lowering& l, std::initializer_list<const Axis*> axes) {
  for (const Axis* a : axes)
    if (a->n + a->before + a->after < a->effective())
      l.fail("its kernel (" + std::to_string(a->effective()) + " wide with dilation) is larger " +
             "than its input axis of " + std::to_string(a->n) + " padded by " +
             std::to_string(a->before) + " + " + std::to_string(a->after));
}

// The conv2d of `x` [C, H, W] with `weight` [Co, Ci/g, kh, kw] and per-axis geometry.
ir::ValueId emit_conv(Lowering& l, ir::ValueId x, const ir::Tensor& weight,
                      const ir::Tensor* bias, Axis h, Axis w, int64_t groups,
                      const std::string& name) {
  const int64_t stride = h.n > 1 ? std::gcd(h.stride, w.stride) : w.stride;
  const int64_t pad = std::max({h.before, h.after, w.before, w.after});
  const int64_t co = weight.shape[0], ci = weight.shape[1];
  const int64_t kh = h.effective() + 2 * pad - h.before - h.after;
  const int64_t kw = w.effective() + 2 * pad - w.before - w.after;
  require_kernel_fits(l, {&h, &w});
  l.require_elements({co, ci, kh, kw}, "its kernel, dilated and padded as one conv2d weight,");
  ir::Tensor k = ir::make_tensor({co, ci, kh, kw}, 0.0, ir::DType::f64);
  const int64_t h0 = pad - h.before, w0 = pad - w.before;
  for (int64_t o = 0; o < co; ++o)
    for (int64_t c = 0; c < ci; ++c)
      for (int64_t i = 0; i < h.k; ++i)
        for (int64_t j = 0; j < w.k; ++j)
          k.data[static_cast<size_t>(((o * ci + c) * kh + h0 + i * h.dilation) * kw + w0 +
                                     j * w.dilation)] =
              weight.data[static_cast<size_t>(((o * ci + c) * h.k + i) * w.k + j)];
  ir::Attrs a;
  a.set("stride", stride);
  a.set("padding", pad);
  a.set("groups", groups);
  std::map<std::string, std::string> params{{"weight", l.param("weight", std::move(k))}};
  if (bias) {
    ir::Tensor b = *bias;
    if (b.numel() == 1) b = ir::make_tensor({co}, b.data[0], ir::DType::f64);
    if (b.numel() != co)
      l.fail("parameter 'bias' has shape " + ir::shape_string(bias->shape) + " but there are " +
             std::to_string(co) + " output channels; give one bias per output channel");
    b.shape = {co};
    params["bias"] = l.param("bias", std::move(b));
  }
  const bool subsample = h.n > 1 && h.stride != w.stride;
  ir::ValueId y = l.emit(ir::Op::conv2d, {x}, std::move(a), std::move(params),
                         subsample ? name + ".dense" : name);
  if (!subsample) return y;
  const bool both = h.stride != stride && w.stride != stride;
  if (h.stride != stride)
    y = keep_every(l, y, h.stride / stride, true, both ? name + ".rows" : name);
  if (w.stride != stride) y = keep_every(l, y, w.stride / stride, false, name);
  return y;
}

void check_spatial(Lowering& l, const ir::Shape& spatial) {
  const ir::Tensor* t = l.numeric("input_shape", false);
  if (!t) return;
  ir::Shape declared;
  for (double d : t->data) declared.push_back(l.whole(d, "input_shape"));
  if (declared != spatial) l.edge_mismatch(declared, "its parameter 'input_shape', spatial axes");
}

ir::ValueId conv(Lowering& l, bool two_d) {
  const ir::Tensor& weight = *l.numeric("weight", true);
  const size_t rank = two_d ? 4 : 3;
  if (weight.shape.size() != rank)
    l.fail("parameter 'weight' has shape " + ir::shape_string(weight.shape) + "; it must be " +
           (two_d ? "[Co, Ci/groups, kh, kw]" : "[Co, Ci/groups, k]"));
  const int64_t groups = l.integer("groups", 1);
  if (groups < 1) l.fail("parameter 'groups' = " + std::to_string(groups) + " must be >= 1");
  const ir::ValueId x = l.input();
  const ir::Shape& xs = l.shape(x);
  const int64_t ci = weight.shape[1] * groups;
  if (xs.size() != rank - 1 || xs[0] != ci)
    l.edge_mismatch(two_d ? ir::Shape{ci, -1, -1} : ir::Shape{ci, -1},
                    "channels first, " + std::to_string(ci) + " input channels = weight axis 1 (" +
                        std::to_string(weight.shape[1]) + ") x groups (" +
                        std::to_string(groups) + "); -1: any size");
  if (weight.shape[0] % groups != 0)
    l.fail("parameter 'weight' has " + std::to_string(weight.shape[0]) +
           " output channels, not a multiple of groups = " + std::to_string(groups));
  check_spatial(l, ir::Shape(xs.begin() + 1, xs.end()));
  const std::vector<int64_t> stride = l.pair("stride", 1), dilation = l.pair("dilation", 1);
  for (int64_t s : stride)
    if (s < 1) l.fail("parameter 'stride' must be >= 1, got " + std::to_string(s));
  for (int64_t d : dilation)
    if (d < 1) l.fail("parameter 'dilation' must be >= 1, got " + std::to_string(d));
  const std::string& name = l.node().name;
  if (two_d) {
    Axis h{xs[1], weight.shape[2], stride[0], dilation[0], 0, 0};
    Axis w{xs[2], weight.shape[3], stride[1], dilation[1], 0, 0};
    read_padding(l, {&h, &w}, 0);
    return emit_conv(l, x, weight, l.numeric("bias", false), h, w, groups, name);
  }
  Axis w{xs[1], weight.shape[2], stride[0], dilation[0], 0, 0};
  read_padding(l, {&w}, 0);
  ir::Tensor k = weight;
  k.shape = {weight.shape[0], weight.shape[1], 1, weight.shape[2]};
  const ir::ValueId x2 = l.reshape(x, {xs[0], 1, xs[1]}, name + ".rows");
  const ir::ValueId y = emit_conv(l, x2, k, l.numeric("bias", false), Axis{}, w, groups,
                                  name + ".conv");
  const ir::Shape& ys = l.shape(y);
  return l.reshape(y, {ys[0], ys[2]}, name);
}

// A pool is a depthwise conv2d: weights 1 (sum) or 1/(kh kw) (average; padded zeros count, as
// PyTorch's default count_include_pad).
ir::ValueId pool(Lowering& l, bool average) {
  const ir::ValueId x = l.input();
  const ir::Shape& xs = l.shape(x);
  if (xs.size() != 3) l.edge_mismatch({-1, -1, -1}, "[C, H, W]; -1: any size");
  if (!l.has("kernel_size")) l.numeric("kernel_size", true);
  const std::vector<int64_t> k = l.pair("kernel_size", 1);
  const std::vector<int64_t> stride = l.has("stride") ? l.pair("stride", 1) : k;
  for (int64_t v : k)
    if (v < 1) l.fail("parameter 'kernel_size' must be >= 1, got " + std::to_string(v));
  for (int64_t s : stride)
    if (s < 1) l.fail("parameter 'stride' must be >= 1, got " + std::to_string(s));
  Axis h{xs[1], k[0], stride[0], 1, 0, 0}, w{xs[2], k[1], stride[1], 1, 0, 0};
  read_padding(l, {&h, &w}, 0);
  // Before the kernel is made: its size comes from parameters, not from data the file holds.
  require_kernel_fits(l, {&h, &w});
  const int64_t c = xs[0];
  l.require_elements({c, 1, k[0], k[1]}, "its pooling kernel, as one conv2d weight,");
  ir::Tensor weight = ir::make_tensor({c, 1, k[0], k[1]},
                                      average ? 1.0 / static_cast<double>(k[0] * k[1]) : 1.0,
                                      ir::DType::f64);
  return emit_conv(l, x, weight, nullptr, h, w, c, l.node().name);
}

}  // namespace

bool is_conv_type(const std::string& type) {
  return type == "Conv1d" || type == "Conv2d" || type == "SumPool2d" || type == "AvgPool2d";
}

ir::ValueId lower_conv(Lowering& l) {
  const std::string& type = l.node().type;
  if (type == "Conv2d") return conv(l, true);
  if (type == "Conv1d") return conv(l, false);
  return pool(l, type == "AvgPool2d");
}

}  // namespace frontend::nir
