// The fixed-point export file (`compile --export-quant FILE.safetensors`,
// docs/fixed-point-export.md): the whole fixed-point graph (the quantize stage's output) as one
// safetensors file, for a PyTorch twin (models/torch/fixed_point_file.py) and for reading back
// into an ir::Graph.
//
//   __metadata__  "format": "neurotile-fixed-point", "version": "1",
//                 "graph": one JSON text of the model, timesteps, inputs, outputs, values (in
//                 ir::Graph::values order) and nodes (in topological order), every attribute a
//                 typed pair [type, value]
//   tensors       every entry of ir::Graph::params under its key, with its own dtype and shape
#pragma once

#include <string>

#include "ir/graph.h"

namespace codegen {

inline constexpr const char* kFixedPointFormat = "neurotile-fixed-point";
inline constexpr const char* kFixedPointVersion = "1";

// The "graph" metadata text of `fixed`: compact JSON, the same bytes for the same graph. Throws
// ir::Error naming what cannot be written (a value id out of range, a name that is not UTF-8).
std::string fixed_point_graph_json(const ir::Graph& fixed);

// Writes `fixed` to `path` through a temporary file renamed into place: the same graph always
// gives the same bytes. Refuses with ir::Error naming the file and the entry, and writes
// nothing, when a parameter holds a non-finite element or a value its dtype cannot hold, a node
// names a parameter the graph does not hold, a parameter is named by no node, or the header
// would exceed the 100 MiB safetensors readers accept.
void write_fixed_point_export(const std::string& path, const ir::Graph& fixed);

// Reads a file write_fixed_point_export wrote back into the graph, validating everything: the
// safetensors container, "format" and "version", the graph JSON's shape and types, every name
// (values, ops, parameter keys) resolving, every tensor named by a node, and the result with
// ir::verify_all and runtime::check_fixed_point_attributes. Throws ir::Error naming the file
// and the entry.
ir::Graph read_fixed_point_export(const std::string& path);

}  // namespace codegen
