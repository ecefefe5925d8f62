// Fuzz target: the NIR reader (compiler/frontend/nir_file.h) on a file image in memory
// (read_nir_image), then the lowering of every file it accepts (lower_nir, docs/nir.md) with a
// step dt, so what the reader lets through reaches the lowering's checks and the IR verifier.
// The refusals of both are ir::Error.
//
// The reader runs HDF5 (the distribution's library, not instrumented): a crash inside it on a
// damaged file is HDF5's unless the stack shows the reader handing it something wrong;
// docs/reliability.md lists what fuzzing found there.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "compiler/frontend/nir_file.h"
#include "compiler/frontend/nir_lower.h"
#include "ir/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  frontend::nir::File file;
  try {
    file = frontend::nir::read_nir_image(
        std::string_view(reinterpret_cast<const char*>(data), size), "input.nir");
  } catch (const ir::Error&) {
    return 0;
  }
  try {
    frontend::NirLowerOptions options;
    options.dt = 1e-3;
    options.timesteps = 2;
    frontend::lower_nir(file, options);
  } catch (const ir::Error&) {
  }
  return 0;
}
