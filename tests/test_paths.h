// Where tests find the project's files and the shared test data.
#pragma once

#include <optional>
#include <string>

namespace testing_paths {

// The project's source folder.
std::string source_dir();
// The built `neurotile` executable.
std::string neurotile_binary();
// The shared test-data folder (../shared/data beside the checkout, or $NEUROTILE_SHARED_DATA),
// or nothing when it is absent: tests that need it then GTEST_SKIP with a message saying so.
std::optional<std::string> shared_data_dir();
// Whether tests of paper-sized models run: not under the sanitizers, whose slowdown would make
// them dominate the suite (the Release suite runs them).
bool paper_sized_tests_enabled();

// A fresh empty temporary folder for one test.
std::string temp_dir(const std::string& tag);

}  // namespace testing_paths

// Skips the current test with a clear message when the shared data folder is not there.
#define REQUIRE_SHARED_DATA(var)                                                           \
  auto var##_opt = testing_paths::shared_data_dir();                                       \
  if (!var##_opt)                                                                          \
    GTEST_SKIP() << "shared test data not found (looked for ../shared/data beside the "    \
                    "checkout and $NEUROTILE_SHARED_DATA): this test needs the reference " \
                    "outputs there";                                                       \
  const std::string var = *var##_opt

// Skips the current test when paper-sized tests are disabled (sanitizer builds).
#define REQUIRE_PAPER_SIZED_TESTS()                                                        \
  if (!testing_paths::paper_sized_tests_enabled())                                         \
  GTEST_SKIP() << "paper-sized model: skipped under the sanitizers, run by the Release suite"
