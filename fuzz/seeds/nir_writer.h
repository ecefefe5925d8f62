// A NIR file written from its in-memory form (frontend::nir::File) in the layout of the `nir`
// package's nir.write (docs/nir-file.md), as tests/nir/nir_corpus.py writes it with h5py: the
// root dataset `version` and group `node`; a node group holds `type` and one dataset per
// parameter (numeric arrays in their dtype, gzip-compressed when `compress` is set and the array
// is not a scalar; strings as variable-length strings), a NIRGraph its group `nodes` and its
// N x 2 string dataset `edges` (an empty edge list as a float64 array of shape (0,), as h5py
// writes it). For the fuzz seeds of the NIR and ntb targets.
#pragma once

#include <string>

#include "compiler/frontend/nir_file.h"

namespace fuzz {

// Throws ir::Error naming `path` when HDF5 cannot write it.
void write_nir_file(const std::string& path, const frontend::nir::File& file, bool compress);

// The nodes the seeds build graphs from, with the reference's fields (tests/nir/nir_corpus.py).
frontend::nir::Node nir_input(const ir::Shape& shape);
frontend::nir::Node nir_output(const ir::Shape& shape);
frontend::nir::Node nir_affine(int64_t out, int64_t in, uint64_t seed);
frontend::nir::Node nir_lif(int64_t n);
frontend::nir::Node nir_li(int64_t n);
frontend::nir::Node nir_cuba_lif(int64_t n);
// A NIRGraph of `nodes` (their names set) in a chain, each feeding the next.
frontend::nir::Node nir_chain(std::vector<frontend::nir::Node> nodes);

}  // namespace fuzz
