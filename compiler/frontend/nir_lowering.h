// The state of one NIR lowering shared by the files that lower its primitives: the IR graph being
// built, the value of each NIR node, and the node at hand with readers of its parameters that
// refuse what docs/nir.md refuses (missing, non-finite, shapes that disagree).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "compiler/frontend/nir_graph_order.h"
#include "compiler/frontend/nir_lower.h"
#include "ir/graph.h"

namespace frontend::nir {

// The largest magnitude of an integer parameter (a size, stride, padding, dilation, axis):
// 2^31 - 1, far beyond any network's, so that sums and products of a few of them stay inside
// int64 and a huge or non-finite value is refused before it is converted.
inline constexpr int64_t kMaxIntegerParameter = (int64_t{1} << 31) - 1;

// A parameter value in an error message: up to 9 significant digits.
std::string num(double x);

class Lowering {
 public:
  Lowering(ir::Graph& graph, const NirLowerOptions& options, const FlatGraph& flat)
      : graph_(graph), options_(options), flat_(flat), values_(flat.nodes.size(), -1) {}

  void lower(size_t index);  // lowers flat node `index`, whose inputs are lowered
  ir::ValueId value_of(size_t index) const { return values_.at(index); }

  // --- the node at hand ---
  const FlatNode& node() const { return *node_; }
  [[noreturn]] void fail(const std::string& why) const;
  bool has(const std::string& key) const;
  // A numeric parameter, every element finite; `required` absent is an error naming it.
  const ir::Tensor* numeric(const std::string& key, bool required) const;
  // A numeric parameter broadcast (NumPy rules, or the same element count) to `shape`.
  ir::Tensor per_element(const std::string& key, const ir::Shape& shape) const;
  // Whether per_element(key, shape) would fit, without making anything: the error it would give,
  // or the parameter.
  const ir::Tensor& check_per_element(const std::string& key, const ir::Shape& shape) const;
  // `x`, an element of parameter `key`, as an integer: an error naming the key unless it is a
  // whole number within ±kMaxIntegerParameter.
  int64_t whole(double x, const std::string& key) const;
  // An error naming `what` unless a tensor of `shape` stays within kMaxDatasetElements elements
  // (checked without overflow): the lowering's own tensors (dilated kernels, pooling weights,
  // selections) are bounded as the file's datasets are.
  void require_elements(const ir::Shape& shape, const std::string& what) const;
  // An integer-valued scalar parameter (shape {} or [1]), `fallback` when absent.
  int64_t integer(const std::string& key, int64_t fallback) const;
  // An int or a pair of ints ([h, w]); `fallback` when absent.
  std::vector<int64_t> pair(const std::string& key, int64_t fallback) const;
  // dt, or an error saying this node needs --dt.
  double dt() const;

  // The node's input: its one source's value, or the sum of its sources' values (`add` nodes),
  // which must agree in shape.
  ir::ValueId input();
  // The error for an edge whose shapes disagree: `expected` is what this node takes.
  [[noreturn]] void edge_mismatch(const ir::Shape& expected, const std::string& because) const;

  // --- building IR ---
  const std::string& param(const std::string& role, ir::Tensor tensor);  // key "<name>.<role>"
  const std::string& store(const std::string& key, ir::Tensor tensor);
  ir::ValueId emit(ir::Op op, std::vector<ir::ValueId> inputs, ir::Attrs attrs,
                   std::map<std::string, std::string> params, const std::string& name);
  // x times `gain` elementwise (`gain` of x's shape); nothing when every gain is 1.
  ir::ValueId scale_each(ir::ValueId x, const ir::Tensor& gain, const std::string& name);
  ir::ValueId reshape(ir::ValueId x, const ir::Shape& shape, const std::string& name);
  const ir::Shape& shape(ir::ValueId v) const { return graph_.value(v).shape; }
  const NirLowerOptions& options() const { return options_; }
  ir::Graph& graph() { return graph_; }
  const FlatGraph& flat() const { return flat_; }

 private:
  ir::Graph& graph_;
  const NirLowerOptions& options_;
  const FlatGraph& flat_;
  std::vector<ir::ValueId> values_;
  const FlatNode* node_ = nullptr;
};

// The primitives, by file: each lowers the node at hand and returns its value.
ir::ValueId lower_dense(Lowering& l);    // Affine, Linear, Scale, Flatten (nir_lower_dense.cpp)
ir::ValueId lower_conv(Lowering& l);     // Conv1d, Conv2d, SumPool2d, AvgPool2d (nir_lower_conv.cpp)
ir::ValueId lower_neuron(Lowering& l);   // Threshold, IF, I, LIF, LI, CubaLIF, CubaLI, Delay
                                         // (nir_lower_neurons.cpp)
bool is_dense_type(const std::string& type);
bool is_conv_type(const std::string& type);
bool is_neuron_type(const std::string& type);

}  // namespace frontend::nir
