// Seeds of the NIR target: the graphs of fuzz/seeds/nir_graphs.h written as nir.write writes
// them, each with its arrays gzip-compressed (nir.write's way) and stored plain.
#include "fuzz/seeds/nir_graphs.h"
#include "fuzz/seeds/nir_writer.h"
#include "fuzz/seeds/seeds.h"

NEUROTILE_FUZZ_SEEDS(nir) {
  for (const auto& [name, file] : fuzz::nir_seed_graphs()) {
    fuzz::write_nir_file(folder + "/" + name + ".nir", file, true);
    fuzz::write_nir_file(folder + "/" + name + "_plain.nir", file, false);
  }
}
