#include "tools/import_quant.h"

#include <array>
#include <cstring>

#include "compiler/codegen/fixed_point_export.h"
#include "ir/error.h"

namespace tools {
namespace {

bool trainable(const ir::Node& node, const std::string& role) {
  return (node.op == ir::Op::conv2d || node.op == ir::Op::linear) &&
         (role == "weight" || role == "bias");
}

// Bitwise, so that a NaN equals itself and 0.0 differs from -0.0.
bool same_doubles(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

bool same_attr(const ir::AttrValue& a, const ir::AttrValue& b) {
  if (a.index() != b.index()) return false;
  if (const auto* x = std::get_if<double>(&a)) return same_doubles({*x}, {std::get<double>(b)});
  if (const auto* x = std::get_if<std::vector<double>>(&a))
    return same_doubles(*x, std::get<std::vector<double>>(b));
  return a == b;
}

}  // namespace

bool is_weight_dependent_attr(const std::string& key) {
  static const std::array<std::string, 4> keys = {"weight_scale", "requant_multiplier",
                                                  "requant_shift", "bias_shift"};
  for (const std::string& k : keys)
    if (k == key) return true;
  return false;
}

ir::Graph import_fixed_point(const std::string& path, const ir::Graph& made) {
  ir::Graph g = codegen::read_fixed_point_export(path);
  const std::string fix = "; --import-quant takes an export of this compile's own model "
                          "(compile --export-quant) whose conv2d and linear weight codes alone "
                          "changed";
  auto fail = [&](const std::string& what) {
    throw ir::Error("--import-quant " + path + ": " + what + fix);
  };
  if (g.model != made.model || g.timesteps != made.timesteps)
    fail("the model is '" + g.model + "' with T = " + std::to_string(g.timesteps) +
         ", the compile's '" + made.model + "' with T = " + std::to_string(made.timesteps));
  if (g.values.size() != made.values.size() || g.nodes.size() != made.nodes.size())
    fail("it holds " + std::to_string(g.nodes.size()) + " nodes and " +
         std::to_string(g.values.size()) + " values, the compile " +
         std::to_string(made.nodes.size()) + " and " + std::to_string(made.values.size()));
  for (size_t i = 0; i < g.values.size(); ++i) {
    const ir::Value& a = g.values[i];
    const ir::Value& b = made.values[i];
    if (a.name != b.name || a.shape != b.shape || a.domain != b.domain || a.timing != b.timing ||
        !same_doubles({a.unit}, {b.unit}))
      fail("value " + std::to_string(i) + " ('" + a.name + "') differs from the compile's ('" +
           b.name + "')");
  }
  if (g.inputs != made.inputs || g.outputs != made.outputs)
    fail("the graph inputs or outputs differ from the compile's");
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const ir::Node& a = g.nodes[i];
    const ir::Node& b = made.nodes[i];
    const std::string where = "node " + std::to_string(i) + " ('" + a.name + "')";
    if (a.name != b.name || a.op != b.op || a.inputs != b.inputs || a.outputs != b.outputs ||
        a.module != b.module)
      fail(where + " differs from the compile's node '" + b.name + "' (" + ir::op_name(b.op) +
           ") in its name, op, module or values");
    if (a.params != b.params) fail(where + ": its parameter keys differ from the compile's");
    const bool synaptic = b.op == ir::Op::conv2d || b.op == ir::Op::linear;
    for (const auto& [key, value] : b.attrs.all()) {
      if (synaptic && is_weight_dependent_attr(key)) continue;
      if (!a.attrs.has(key) || !same_attr(a.attrs.all().at(key), value))
        fail(where + ": attribute '" + key + "' differs from the compile's");
    }
    for (const auto& [key, value] : a.attrs.all())
      if (!b.attrs.has(key)) fail(where + ": attribute '" + key + "' is not the compile's");
    for (const auto& [role, key] : b.params) {
      const ir::Tensor& x = g.param(key);
      const ir::Tensor& y = made.param(key);
      if (x.shape != y.shape || x.dtype != y.dtype)
        fail(where + ": parameter '" + key + "' has another shape or dtype than the compile's");
      if (!trainable(b, role) && !same_doubles(x.data, y.data))
        fail(where + ": parameter '" + key + "' (" + role + ") differs from the compile's; only "
             "conv2d and linear weights and biases may");
    }
  }
  return g;
}

}  // namespace tools
