#include "fuzz/seeds/seeds.h"

#include <cstdlib>
#include <string>

#include "ir/atomic_file.h"
#include "ir/error.h"

namespace fuzz {

std::map<std::string, SeedWriter>& seed_writers() {
  static std::map<std::string, SeedWriter> writers;
  return writers;
}

void write_seed(const std::string& folder, const std::string& name, const std::string& bytes) {
  ir::write_file_atomically(folder + "/" + name, bytes);
}

const std::string& source_dir() {
  static const std::string dir = NEUROTILE_SOURCE_DIR;
  return dir;
}

void run_seed_command(const std::string& command) {
  const int status = std::system(command.c_str());
  if (status != 0)
    throw ir::Error("writing seeds failed (exit status " + std::to_string(status) + "): " + command);
}

}  // namespace fuzz
