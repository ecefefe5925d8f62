// Seeds of the ntb target: the NIR graphs of fuzz/seeds/nir_graphs.h compiled (dt 1 ms, T = 2) by
// the compile driver: on one tianjic chip, on two (routes crossing chips) and on three loihi
// chips. Small binaries (a few KB), so the fuzzer runs thousands of loads a second; the VLA's
// tiny model compiles to 9 MB, too large to fuzz in process.
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "compiler/driver/driver.h"
#include "fuzz/seeds/nir_graphs.h"
#include "fuzz/seeds/nir_writer.h"
#include "fuzz/seeds/seeds.h"

NEUROTILE_FUZZ_SEEDS(ntb) {
  namespace fs = std::filesystem;
  const fs::path scratch =
      fs::temp_directory_path() / ("neurotile-ntb-seeds-" + std::to_string(getpid()));
  fs::create_directories(scratch);
  struct Target {
    const char* suffix;
    const char* hw;
    int32_t chips;
  };
  const Target targets[] = {{"", "tianjic", 1}, {"_2chips", "tianjic", 2}, {"_loihi_3chips", "loihi", 3}};
  for (const auto& [name, file] : fuzz::nir_seed_graphs()) {
    if (file.graph.nodes.empty()) continue;  // an empty graph has no layer to compile
    const std::string nir_path = (scratch / (name + ".nir")).string();
    fuzz::write_nir_file(nir_path, file, true);
    for (const Target& t : targets) {
      driver::CompileOptions options;
      options.checkpoint = nir_path;
      options.nir.dt = 1e-3;
      options.nir.timesteps = 2;
      options.hw = t.hw;
      options.mapping.chips = t.chips;
      const driver::Compilation c = driver::compile(options);
      fuzz::write_seed(folder, name + t.suffix + ".ntb", c.binary);
    }
  }
  fs::remove_all(scratch);
}
