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
