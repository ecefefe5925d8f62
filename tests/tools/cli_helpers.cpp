#include "tests/tools/cli_helpers.h"

#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <sys/wait.h>

#include "tests/test_paths.h"

namespace cli {

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Result run(const std::string& args) {
  const std::string dir = testing_paths::temp_dir("cli");
  const std::string out = dir + "/out", err = dir + "/err";
  const std::string command =
      "'" + testing_paths::neurotile_binary() + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(command.c_str());
  Result r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_file(out);
  r.err = read_file(err);
  std::system(("rm -rf '" + dir + "'").c_str());
  return r;
}

}  // namespace cli
