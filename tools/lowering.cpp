#include "tools/lowering.h"

#include <iostream>

#include "ir/error.h"

namespace tools {

void add_lowering_options(CLI::App* cmd, LoweringArgs& args) {
  cmd->add_option("--model", args.model, "model config (default: the checkpoint's metadata)");
  cmd->add_flag("--strict", args.strict, "unexpected checkpoint keys are an error");
  cmd->add_option("--weight-bits", args.weight_bits,
                  "fixed-point weight width: 4, 8 or 16 (default: the hardware profile's)");
  cmd->add_option("--calib", args.calib_dir,
                  "calibrate on the observation files (*.json) of this folder "
                  "(default: synthetic observations)");
  cmd->add_option("--calib-count", args.calib_count,
                  "synthetic calibration observations when --calib is not given (default 2)");
  add_checkpoint_key_options(cmd, args);
  add_nir_options(cmd, args);
}

void add_checkpoint_key_options(CLI::App* cmd, LoweringArgs& args) {
  cmd->add_option_function<std::string>(
      "--state-dict-key", [&args](const std::string& key) { args.state_dict_key = key; },
      "a .pt file: the dotted path of the dict holding the weights, e.g. state_dict or "
      "model.ema; \"\" for the top level (default: detected)");
  cmd->add_option("--allow-global", args.allow_global,
                  "a .pt file: a global MODULE.NAME beyond the weights' (e.g. "
                  "argparse.Namespace) read as an inert record, skipped and listed; repeatable")
      ->allow_extra_args(false)
      ->delimiter(',');
  cmd->add_option("--rename", args.rename,
                  "rename the checkpoint's keys by the rules 'REGEX -> REPLACEMENT' of this file "
                  "(docs/checkpoint-keys.md)");
}

frontend::CheckpointKeyOptions checkpoint_key_options(const LoweringArgs& args) {
  frontend::CheckpointKeyOptions keys;
  keys.read.state_dict_key = args.state_dict_key;
  keys.read.inert_globals = args.allow_global;
  keys.rename = args.rename;
  return keys;
}

void add_nir_options(CLI::App* cmd, LoweringArgs& args) {
  cmd->add_option("--dt", args.dt,
                  "NIR file: the Euler step in seconds (required for neurons and delays)");
  cmd->add_option("--timesteps", args.timesteps, "NIR file: timesteps T (default 1)");
  cmd->add_option("--input-domain", args.input_domain,
                  "NIR file: spike (default) or real, the domain of every graph input");
}

frontend::NirLowerOptions nir_options(const LoweringArgs& args) {
  frontend::NirLowerOptions o;
  if (args.dt != 0) o.dt = args.dt;
  o.timesteps = args.timesteps;
  if (args.input_domain == "real") o.input_domain = ir::Domain::real;
  else if (args.input_domain != "spike")
    throw ir::Error("--input-domain must be spike or real, not '" + args.input_domain + "'");
  return o;
}

driver::CompileOptions compile_options(const LoweringArgs& args, const std::string& stop_after) {
  driver::CompileOptions options;
  options.checkpoint = args.checkpoint;
  options.model = args.model;
  options.strict = args.strict;
  options.warnings = &std::cerr;
  options.keys = checkpoint_key_options(args);
  options.hw = args.hw;
  options.weight_bits = args.weight_bits;
  options.calibration.folder = args.calib_dir;
  options.calibration.count = args.calib_count;
  options.stop_after = stop_after;
  options.nir = nir_options(args);
  options.nir_firing_rate = args.firing_rate;
  return options;
}

}  // namespace tools
