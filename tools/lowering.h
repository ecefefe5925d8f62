// The options every command that compiles a checkpoint shares (--model, --strict,
// --weight-bits, --calib, --calib-count, the NIR options --dt, --timesteps, --input-domain, and
// the profile), as the compile driver's options.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "compiler/driver/driver.h"

namespace tools {

struct LoweringArgs {
  std::string checkpoint;
  std::string model;
  bool strict = false;
  int weight_bits = 0;        // 0: the hardware profile's default width
  std::string hw = "tianjic";
  std::string calib_dir;      // observation files; empty: synthetic observations
  int64_t calib_count = 2;    // synthetic calibration observations
  // A NIR file (docs/nir.md): the step in seconds (0: not given), T, the inputs' domain, and
  // compile's assumed firing rate.
  double dt = 0;
  int64_t timesteps = 1;
  std::string input_domain = "spike";
  double firing_rate = 0.15;
  // How the checkpoint's weights are found and named (docs/checkpoint-keys.md).
  std::optional<std::string> state_dict_key;  // --state-dict-key
  std::vector<std::string> allow_global;      // --allow-global, each MODULE.NAME
  std::string rename;                         // --rename FILE
};

// Adds --model, --strict, --weight-bits, --calib, --calib-count, the checkpoint key options and
// the NIR options to `cmd` (not --hw: each command says what the profile is for).
void add_lowering_options(CLI::App* cmd, LoweringArgs& args);
// Adds --state-dict-key, --allow-global and --rename (how a checkpoint's weights are found and
// named).
void add_checkpoint_key_options(CLI::App* cmd, LoweringArgs& args);
// The load_model options of --state-dict-key, --allow-global and --rename.
frontend::CheckpointKeyOptions checkpoint_key_options(const LoweringArgs& args);
// Adds --dt, --timesteps and --input-domain (how a NIR file is lowered).
void add_nir_options(CLI::App* cmd, LoweringArgs& args);
// The lowering options of --dt, --timesteps and --input-domain (ir::Error naming a bad one).
frontend::NirLowerOptions nir_options(const LoweringArgs& args);

// The driver's options for `args`, stopping after `stop_after` (driver::stage_names()).
driver::CompileOptions compile_options(const LoweringArgs& args, const std::string& stop_after);

}  // namespace tools
