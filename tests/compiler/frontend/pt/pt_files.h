// The checkpoints tests/compiler/frontend/pt/write_pt_files.py writes with Debian's torch: the
// folder the ctest fixture pt_files wrote ($NEUROTILE_PT_FILES), else made once per test process
// in a temporary folder.
#pragma once

#include <optional>
#include <string>

namespace pt_testing {

// The folder holding the files, or nothing when /usr/bin/python3 cannot import torch (then
// `why_missing` says what to install).
std::optional<std::string> pt_files_dir();
const std::string& why_missing();

// Runs the helper's --convert: the tensors of `safetensors` as a Lightning-style .pt at `pt`.
// Returns the helper's exit code.
int convert_to_pt(const std::string& safetensors, const std::string& pt);

}  // namespace pt_testing

// Skips the current test when the files could not be written; else declares `var` as the folder.
#define REQUIRE_PT_FILES(var)                                                  \
  auto var##_opt = pt_testing::pt_files_dir();                                 \
  if (!var##_opt) GTEST_SKIP() << pt_testing::why_missing();                   \
  const std::string var = *var##_opt
