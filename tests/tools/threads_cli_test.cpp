// NEUROTILE_THREADS end to end: the same fixed-point results and the same compiled bytes with
// one worker thread and with two, and a clear error for a value that is not a thread count.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "tests/testing.h"

namespace {

using cli::read_file;

class ThreadsCli : public cli::SharedDirSuite<ThreadsCli> {
 protected:
  static void SetUpTestSuite() {
    make_dir("threads-cli");
    const auto r = cli::run("init-checkpoint --model tiny --seed 3 -o " + path("t.safetensors"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  void TearDown() override { unsetenv("NEUROTILE_THREADS"); }

  // Runs the CLI with NEUROTILE_THREADS = threads (the child inherits the environment).
  static cli::Result run_with(const char* threads, const std::string& args) {
    setenv("NEUROTILE_THREADS", threads, 1);
    return cli::run(args);
  }
};

TEST_F(ThreadsCli, OneAndTwoThreadsGiveTheSameFixedPointRunAndTheSameBinary) {
  for (const char* threads : {"1", "2"}) {
    const std::string tag(threads);
    auto r = run_with(threads, "eval " + path("t.safetensors") +
                                   " --synthetic --seed 2 --stage fixed --precision f64 --json " +
                                   path("eval" + tag + ".json"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = run_with(threads, "compile " + path("t.safetensors") + " --report-count 1 -o " +
                              path("t" + tag + ".ntb"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_FALSE(read_file(path("eval1.json")).empty());
  EXPECT_EQ(read_file(path("eval1.json")), read_file(path("eval2.json")));
  EXPECT_FALSE(read_file(path("t1.ntb")).empty());
  EXPECT_EQ(read_file(path("t1.ntb")), read_file(path("t2.ntb")));
}

TEST_F(ThreadsCli, AValueThatIsNotAThreadCountIsAnErrorNamingTheVariable) {
  for (const char* bad : {"0", "two", "-3"}) {
    const auto r = run_with(bad, "eval " + path("t.safetensors") +
                                     " --synthetic --seed 2 --stage fixed --json " +
                                     path("bad.json"));
    EXPECT_NE(r.exit_code, 0) << bad;
    EXPECT_CONTAINS(r.err, "NEUROTILE_THREADS is '" + std::string(bad) + "'");
    EXPECT_FALSE(std::filesystem::exists(path("bad.json"))) << bad;
  }
}

}  // namespace
