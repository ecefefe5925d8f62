#include "tests/compiler/frontend/pt/pt_files.h"

#include <cstdlib>
#include <sys/wait.h>

#include <filesystem>

#include "tests/test_paths.h"
#include "tests/testing.h"

namespace pt_testing {
namespace {

std::string helper() {
  return testing_paths::source_dir() + "/tests/compiler/frontend/pt/write_pt_files.py";
}

int run(const std::string& args, const std::string& log) {
  const int status = std::system(("/usr/bin/python3 '" + helper() + "' " + args + " > '" + log +
                                  "' 2>&1")
                                     .c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

struct Files {
  std::optional<std::string> dir;
  std::string why;
};

const Files& files() {
  static const Files made = [] {
    Files f;
    // Written once by the ctest fixture pt_files; else (the test binary run by hand) here.
    if (const char* shared = std::getenv("NEUROTILE_PT_FILES")) {
      if (std::filesystem::exists(std::string(shared) + "/complete")) {
        f.dir = shared;
        return f;
      }
    }
    const std::string dir = testing_paths::temp_dir("pt-files");
    const std::string log = dir + "/helper.log";
    const int code = run("'" + dir + "/files'", log);
    if (code == 0) {
      f.dir = dir + "/files";
    } else {
      f.why = code == 77 ? "/usr/bin/python3 cannot import torch: install python3-torch "
                           "(tools/setup.sh) to run the .pt reader's tests"
                         : "write_pt_files.py failed (exit " + std::to_string(code) +
                               "): " + testing_helpers::read_file(log);
    }
    return f;
  }();
  return made;
}

}  // namespace

std::optional<std::string> pt_files_dir() {
  const Files& f = files();
  if (!f.dir && f.why.find("failed") != std::string::npos) {
    // A helper that runs but fails is a broken test, not a missing package.
    ADD_FAILURE() << f.why;
  }
  return f.dir;
}

const std::string& why_missing() { return files().why; }

int convert_to_pt(const std::string& safetensors, const std::string& pt) {
  return run("--convert '" + safetensors + "' '" + pt + "'", pt + ".log");
}

int convert_to_pt_layouts(const std::string& safetensors, const std::string& dir) {
  return run("--convert-layouts '" + safetensors + "' '" + dir + "'", dir + "/convert.log");
}

}  // namespace pt_testing
