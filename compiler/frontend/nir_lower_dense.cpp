// Affine, Linear, Scale and Flatten (docs/nir.md, table): a linear over the last axis, an
// elementwise scale, a reshape.
#include <cstdint>

#include "compiler/frontend/nir_lowering.h"
#include "ir/error.h"

namespace frontend::nir {
namespace {

ir::ValueId affine(Lowering& l) {
  const ir::Tensor& w = *l.numeric("weight", true);
  if (w.shape.size() != 2)
    l.fail("parameter 'weight' has shape " + ir::shape_string(w.shape) + "; it must be [out, in]");
  const ir::ValueId x = l.input();
  const ir::Shape& xs = l.shape(x);
  if (xs.back() != w.shape[1])
    l.edge_mismatch({w.shape[1]}, "its weight is " + ir::shape_string(w.shape) +
                    ", so its input's last axis must have " + std::to_string(w.shape[1]) +
                    " elements");
  std::map<std::string, std::string> params{{"weight", l.param("weight", w)}};
  if (l.node().type == "Affine") {
    const ir::Tensor& b = *l.numeric("bias", true);
    if (b.numel() != w.shape[0])
      l.fail("parameter 'bias' has shape " + ir::shape_string(b.shape) + " but 'weight' " +
             ir::shape_string(w.shape) + " has " + std::to_string(w.shape[0]) +
             " outputs; give one bias per output");
    ir::Tensor bias = b;
    bias.shape = {w.shape[0]};
    params["bias"] = l.param("bias", std::move(bias));
  }
  return l.emit(ir::Op::linear, {x}, {}, std::move(params), l.node().name);
}

ir::ValueId scale(Lowering& l) {
  const ir::ValueId x = l.input();
  const ir::Tensor factor = l.per_element("scale", l.shape(x));
  const ir::ValueId y = l.scale_each(x, factor, l.node().name);
  return y == x ? l.reshape(x, l.shape(x), l.node().name) : y;
}

// NIR Flatten: axes start_dim..end_dim of the per-timestep shape become one (negative: from the
// end).
ir::ValueId flatten(Lowering& l) {
  const ir::ValueId x = l.input();
  const ir::Shape& xs = l.shape(x);
  if (const ir::Tensor* t = l.numeric("input_type", false)) {
    ir::Shape declared;
    for (double d : t->data) declared.push_back(l.whole(d, "input_type"));
    if (declared != xs) l.edge_mismatch(declared, "its parameter 'input_type'");
  }
  const auto rank = static_cast<int64_t>(xs.size());
  int64_t start = l.integer("start_dim", 0), end = l.integer("end_dim", -1);
  if (start < 0) start += rank;
  if (end < 0) end += rank;
  if (start < 0 || end >= rank || start > end)
    l.fail("start_dim " + std::to_string(l.integer("start_dim", 0)) + " and end_dim " +
           std::to_string(l.integer("end_dim", -1)) + " do not name axes of its input " +
           ir::shape_string(xs) + " (per-timestep shape, no batch axis)");
  ir::Shape out(xs.begin(), xs.begin() + start);
  int64_t merged = 1;
  for (int64_t a = start; a <= end; ++a) merged *= xs[static_cast<size_t>(a)];
  out.push_back(merged);
  out.insert(out.end(), xs.begin() + end + 1, xs.end());
  return l.reshape(x, out, l.node().name);
}

}  // namespace

bool is_dense_type(const std::string& type) {
  return type == "Affine" || type == "Linear" || type == "Scale" || type == "Flatten";
}

ir::ValueId lower_dense(Lowering& l) {
  const std::string& type = l.node().type;
  if (type == "Scale") return scale(l);
  if (type == "Flatten") return flatten(l);
  return affine(l);
}

}  // namespace frontend::nir
