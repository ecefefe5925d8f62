// `compile --import-quant FILE.safetensors`: the quantize stage's fixed-point graph replaced by a
// fixed-point export of the same model whose conv2d and linear nodes carry other weight codes
// (docs/quantization-aware-training.md: weights fine-tuned on the fixed-point form).
#pragma once
#include <string>

#include "ir/graph.h"

namespace tools {

// The requantization attributes a synaptic node's new weights change; every other attribute of
// every node must be the compile's own.
bool is_weight_dependent_attr(const std::string& key);

// The graph of the export at `path` (codegen::read_fixed_point_export, which verifies it) after
// checking that it is `made`, the graph the compile's quantize stage made, except for the weight
// and bias codes of conv2d and linear nodes (same shapes and dtypes) and their attributes
// is_weight_dependent_attr names: the same model, timesteps, values, inputs and outputs, nodes in
// the same order with the same names, ops, values, parameter keys and other attributes, and every
// other parameter identical. Throws ir::Error naming the file and the first difference.
ir::Graph import_fixed_point(const std::string& path, const ir::Graph& made);

}  // namespace tools
