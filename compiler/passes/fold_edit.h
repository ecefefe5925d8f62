// Edits the folding passes share: merging a node into the one producing its input, and writing
// folded parameters under keys no unfolded node still reads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ir/graph.h"
#include "ir/tensor.h"

namespace passes {

// For every value, the indices of the nodes that read it, in graph order.
std::vector<std::vector<int32_t>> readers_of(const ir::Graph& graph);

// Whether `value` is read by exactly one node and is no graph output: only then can the node
// producing it absorb that reader.
bool single_reader(const ir::Graph& graph, const std::vector<std::vector<int32_t>>& readers,
                   ir::ValueId value);

// Node `producer` produces `taken` (the output of a node being folded away) instead of its own
// output, so value names downstream stay; the old output is left orphaned for without_nodes to
// drop. The caller guarantees the producer now computes what `taken` held.
void adopt_output(ir::Graph& graph, int32_t producer, ir::ValueId taken);

// A parameter a pass writes: role `role` of each node in `nodes` gets `value`. The key is
// `base_key` itself when every node referencing base_key today is in `nodes` (its contents are
// then replaced; no unfolded reader sees them), else a fresh key made from base_key and the
// pass's suffix.
struct ParamWrite {
  std::vector<int32_t> nodes;
  std::string role;
  std::string base_key;
  ir::Tensor value;
};

// Applies `writes` in order; writes of equal contents to one base key are merged first. Compute
// every value before applying: a write may replace a tensor another fold reads. The values are
// moved into the graph (pass the writes with std::move: no copy of a folded weight is made).
void apply_param_writes(ir::Graph& graph, std::vector<ParamWrite> writes,
                        const std::string& suffix);

// Deletes the parameters no node references any more.
void prune_unused_params(ir::Graph& graph);

// The key a bias created for a node with weight `weight_key` starts from: "x.weight" -> "x.bias",
// anything else -> weight_key + ".bias".
std::string bias_key_for(const std::string& weight_key);

// How a folded parameter is stored. Folds compute in float64 and keep the float64 result
// (DType::f64), so the float64 interpreter reproduces the unfolded graph to float64 rounding; the
// one rounding to float32 happens where a float32 copy is made (the float32 interpreter, a
// float32 export), which gives the float64 products rounded once, as models/torch/fuse.py does.
ir::Tensor folded_tensor(ir::Shape shape, std::vector<double> data);

// The parameter `role` of `node` as float64 values, or `fallback_size` zeros when the node has no
// such role (an absent bias).
std::vector<double> param_or_zeros(const ir::Graph& graph, const ir::Node& node,
                                   const std::string& role, int64_t fallback_size);

}  // namespace passes
