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
// Returns the helper's exit code; its output is in `pt`.log.
int convert_to_pt(const std::string& safetensors, const std::string& pt);

// Runs the helper's --convert-layouts: the tensors of `safetensors` in `dir` as every layout of
// write_pt_files.py's LAYOUTS (lightning.ckpt, model_prefix.ckpt with Lightning's `model.`,
// ddp.pt with `module.`, nested.pt under run.weights, training.pt as a training script saves it
// with an argparse.Namespace, extra_key.pt with an unused 'ema.decay'). Returns the helper's exit
// code; its output is in `dir`/convert.log.
int convert_to_pt_layouts(const std::string& safetensors, const std::string& dir);

}  // namespace pt_testing

// Skips the current test when the files could not be written; else declares `var` as the folder.
#define REQUIRE_PT_FILES(var)                                                  \
  auto var##_opt = pt_testing::pt_files_dir();                                 \
  if (!var##_opt) GTEST_SKIP() << pt_testing::why_missing();                   \
  const std::string var = *var##_opt
