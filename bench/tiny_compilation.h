// The tiny model (models/tiny.json) compiled once in-process for the benchmarks that need a whole
// program: a synthetic checkpoint written to a temporary file, then the compile driver with its
// defaults (tianjic, anneal) up to codegen.
#pragma once

#include "compiler/driver/driver.h"
#include "runtime/program.h"

namespace bench {

// Synthetic tiny checkpoint seed 1 (fused SIE, as `neurotile demo` makes its checkpoint), compiled
// with driver::compile's defaults. Made on first use.
const driver::Compilation& tiny_compilation();

// The binary of tiny_compilation() read back by the loader.
const runtime::Program& tiny_program();

}  // namespace bench
