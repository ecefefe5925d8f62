// The NIR graphs the seeds of the NIR and ntb targets are made from (fuzz/seeds/nir_writer.h
// writes them): small networks of every kind the lowering maps differently, after
// tests/nir/nir_corpus.py.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "compiler/frontend/nir_file.h"

namespace fuzz {

// (name, file): a fully connected LIF net, a recurrent CubaLIF net, a nested subgraph, a conv
// net (Conv2d, IF, SumPool2d, Flatten), a fan-in and an empty graph.
std::vector<std::pair<std::string, frontend::nir::File>> nir_seed_graphs();

}  // namespace fuzz
