// fuzz_make_seeds OUT [NAME...]: writes the starting corpus of every fuzz target (or of those
// named) into OUT/<name>/, each made by the project's own writers (fuzz/seeds/<name>_seeds.cpp),
// so no binary input is checked in. Existing files of OUT/<name>/ are replaced.
#include <cstdio>
#include <exception>
#include <filesystem>
#include <set>
#include <string>

#include "fuzz/seeds/seeds.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT [NAME...]\n", argv[0]);
    return 1;
  }
  namespace fs = std::filesystem;
  const fs::path out(argv[1]);
  const std::set<std::string> wanted(argv + 2, argv + argc);
  for (const std::string& name : wanted)
    if (!fuzz::seed_writers().count(name)) {
      std::fprintf(stderr, "fuzz_make_seeds: no seeds for '%s'; fuzz/seeds/ has:", name.c_str());
      for (const auto& [known, writer] : fuzz::seed_writers()) std::fprintf(stderr, " %s", known.c_str());
      std::fprintf(stderr, "\n");
      return 1;
    }
  try {
    for (const auto& [name, writer] : fuzz::seed_writers()) {
      if (!wanted.empty() && !wanted.count(name)) continue;
      const fs::path folder = out / name;
      fs::remove_all(folder);
      fs::create_directories(folder);
      writer(folder.string());
      size_t count = 0;
      for (const auto& entry : fs::directory_iterator(folder)) count += entry.is_regular_file();
      std::printf("%s: %zu seeds in %s\n", name.c_str(), count, folder.c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz_make_seeds: %s\n", e.what());
    return 1;
  }
  return 0;
}
