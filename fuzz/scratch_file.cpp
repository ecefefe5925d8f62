#include "fuzz/scratch_file.h"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace fuzz {
namespace {

namespace fs = std::filesystem;

// $TMPDIR when set, else /dev/shm (memory: rewriting a file there per input costs no disk
// writeback, which on ext4 replacing a file's contents forces at every close), else /tmp.
std::string base_folder() {
  const char* tmp = std::getenv("TMPDIR");
  if (tmp && *tmp) return tmp;
  std::error_code ec;
  if (fs::is_directory("/dev/shm", ec) && access("/dev/shm", W_OK) == 0) return "/dev/shm";
  return "/tmp";
}

std::string make_folder() {
  std::string pattern = base_folder() + "/neurotile-fuzz-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    std::perror(("neurotile fuzz: cannot create a scratch folder in " + base_folder()).c_str());
    std::abort();
  }
  return pattern;
}

void remove_folder() {
  std::error_code ignored;
  fs::remove_all(scratch_folder(), ignored);
}

}  // namespace

const std::string& scratch_folder() {
  static const std::string folder = make_folder();
  static const bool registered = std::atexit(remove_folder) == 0;
  (void)registered;
  return folder;
}

std::string write_scratch_file(const std::string& name, const uint8_t* bytes, size_t size) {
  const std::string path = scratch_folder() + "/" + name;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes), static_cast<std::streamsize>(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "neurotile fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

}  // namespace fuzz
