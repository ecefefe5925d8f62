// The NIR files on which HDF5 itself crashes, loops forever or allocates terabytes
// (fuzz/regressions/nir_hdf5/README.md): neurotile reads NIR files in a child process
// (compiler/frontend/nir_sandbox.h), so each is a clean refusal: exit status 1 (not a crash),
// an error naming the file and the fix on stderr, within a bound, and no output file.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

namespace fs = std::filesystem;

std::vector<std::string> hostile_files() {
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(testing_paths::source_dir() + "/fuzz/regressions/nir_hdf5"))
    if (entry.path().extension() == ".nir") files.push_back(entry.path().string());
  return files;
}

// The reader's time limit for these runs: the endless loop ends after it.
constexpr int kSeconds = 5;

class HostileNirCliTest : public ::testing::Test {
 protected:
  void SetUp() override { setenv("NEUROTILE_NIR_READ_SECONDS", std::to_string(kSeconds).c_str(), 1); }
  void TearDown() override { unsetenv("NEUROTILE_NIR_READ_SECONDS"); }
};

TEST_F(HostileNirCliTest, EveryFileOnWhichHdf5FailsIsRefusedCleanlyByInspect) {
  const std::vector<std::string> files = hostile_files();
  ASSERT_EQ(files.size(), 10u);
  for (const std::string& file : files) {
    const auto start = std::chrono::steady_clock::now();
    const cli::Result r = cli::run("inspect '" + file + "' --dt 1e-3");
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    // The time limit (CPU or wall clock) plus the start of the process, sanitizers included.
    EXPECT_LT(seconds, kSeconds + 30) << file;
    EXPECT_EQ(r.exit_code, 1) << file << "\n" << r.err;  // a crash of neurotile is 128 + signal
    EXPECT_CONTAINS(r.err, "cannot read NIR file '" + file + "'");
    EXPECT_CONTAINS(r.err, "export it again (nir.write)");
    EXPECT_EQ(r.out, "") << file;
  }
}

TEST_F(HostileNirCliTest, TheEndlessGlobalHeapLoopStopsAtTheTimeLimitNamingIt) {
  const std::string file = testing_paths::source_dir() + "/fuzz/regressions/nir_hdf5/global_heap_loop.nir";
  const cli::Result r = cli::run("inspect '" + file + "' --dt 1e-3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "did not finish within " + std::to_string(kSeconds) + " s");
}

TEST_F(HostileNirCliTest, TheIntegerOfImpossibleSizeIsRefusedBeforeHdf5OverReadsItsChunk) {
  const std::string file = testing_paths::source_dir() + "/fuzz/regressions/nir_hdf5/chunk_over_read.nir";
  const cli::Result r = cli::run("inspect '" + file + "' --dt 1e-3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "has an integer type of 1032 bytes; NIR integers are 1, 2, 4 or 8 bytes");
}

TEST_F(HostileNirCliTest, CompileWritesNoOutputFileForAnyOfThem) {
  const std::string dir = testing_paths::temp_dir("hostile-nir");
  for (const std::string& file : hostile_files()) {
    const std::string out = dir + "/" + fs::path(file).stem().string() + ".ntb";
    const cli::Result r = cli::run("compile '" + file + "' --dt 1e-3 --timesteps 4 -o '" + out + "'");
    EXPECT_EQ(r.exit_code, 1) << file << "\n" << r.err;
    EXPECT_CONTAINS(r.err, "cannot read NIR file '" + file + "'");
    EXPECT_FALSE(fs::exists(out)) << out;
  }
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST_F(HostileNirCliTest, ABadTimeLimitSettingIsRefusedNamingIt) {
  setenv("NEUROTILE_NIR_READ_SECONDS", "soon", 1);
  const std::string file = testing_paths::source_dir() + "/fuzz/regressions/nir_hdf5/global_heap_segv.nir";
  const cli::Result r = cli::run("inspect '" + file + "' --dt 1e-3");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_CONTAINS(r.err, "NEUROTILE_NIR_READ_SECONDS='soon' is not a whole number of seconds");
}

}  // namespace
