// The NIR file (Neuromorphic Intermediate Representation, HDF5) as it is stored: the graph of
// named nodes, each with its type string and its parameter datasets, and the edges between them.
// The layout is that of the `nir` package's nir/serialization.py (docs/nir-file.md). Reading
// checks the layout only; what the nodes mean (types, shapes, values, edges) is the lowering's
// to check.
//
// read_nir reads the file in a child process (nir_sandbox.h): HDF5 is not safe on malformed files,
// and whatever it does to the child (a crash, an endless loop, a huge allocation) becomes an
// ir::Error. The in-process readers are not thread-safe: the HDF5 library they read with is built
// without thread safety, so they must not run on two threads at once (nor beside any other use of
// HDF5 in the process).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ir/tensor.h"

namespace frontend::nir {

struct Param {                       // one dataset of a node
  ir::Tensor tensor;                 // numeric: shape as stored (scalar = shape {}), data as double
  std::optional<std::string> text;   // a string dataset instead (e.g. padding "same")
};

struct Node {
  std::string name;                        // its key in the parent's `nodes` ("" for the root)
  std::string type;                        // "Affine", "LIF", "NIRGraph", ...
  std::map<std::string, Param> params;     // every dataset but `type` (and `nodes`/`edges`)
  std::vector<Node> nodes;                 // NIRGraph only: its nodes, in file (name) order
  std::vector<std::pair<std::string, std::string>> edges;  // NIRGraph only: (source, target)
};

struct File {
  std::string path;
  std::string version;  // the `version` dataset
  Node graph;           // the root `node` group (type NIRGraph)
};

// NIRGraphs nested deeper than this (the root is depth 1) are refused.
inline constexpr int kMaxNesting = 32;
// A dataset declaring more elements than this is refused before it is read (1 GiB as doubles).
inline constexpr long long kMaxDatasetElements = 1LL << 27;

// Reads and validates the layout (not the semantics): throws ir::Error naming the file, the
// node path ("node/nodes/lif1"), the dataset and the problem. Refuses: a file that is not HDF5
// (or is truncated), no `version` or `node`, a node without `type`, a NIRGraph without `nodes`
// or `edges`, a dataset of an HDF5 type other than integer, float or string, a dataset larger
// than kMaxDatasetElements or than its file could hold, and nesting beyond kMaxNesting.
// The file is read in a child process limited to kChildSeconds (NEUROTILE_NIR_READ_SECONDS) and
// child_memory_limit(its size) (nir_sandbox.h); a crash, timeout or exhausted memory there is an
// ir::Error naming the file and what happened. The result and the errors are those of
// read_nir_in_process.
File read_nir(const std::string& path);

// read_nir in this process, with nothing between HDF5 and the caller: for trusted files only.
File read_nir_in_process(const std::string& path);

// read_nir_in_process on the bytes of a NIR file in memory (an HDF5 file image, opened with HDF5's core
// driver: nothing is read from or written to disk); `name` stands for the file in File::path and
// in the errors. The same checks and errors as read_nir, the declared sizes checked against
// bytes.size().
File read_nir_image(std::string_view bytes, const std::string& name);

}  // namespace frontend::nir
