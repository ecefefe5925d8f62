#include "fuzz/seeds/seeds.h"

#include "ir/atomic_file.h"

namespace fuzz {

std::map<std::string, SeedWriter>& seed_writers() {
  static std::map<std::string, SeedWriter> writers;
  return writers;
}

void write_seed(const std::string& folder, const std::string& name, const std::string& bytes) {
  ir::write_file_atomically(folder + "/" + name, bytes);
}

}  // namespace fuzz
