// Running the neurotile CLI from tests.
#pragma once

#include <string>

namespace cli {

struct Result {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

// Runs `neurotile <args>` (args as one shell-quoted string) and captures both streams.
Result run(const std::string& args);

// The file's bytes ("" when it does not exist).
std::string read_file(const std::string& path);

}  // namespace cli
