#include "tools/lowering.h"

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "compiler/frontend/load_model.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/passes/quantize.h"
#include "ir/error.h"
#include "runtime/default_vocabulary.h"
#include "runtime/hardware_profile.h"
#include "runtime/observation.h"
#include "tools/observation_input.h"

namespace tools {
namespace fs = std::filesystem;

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
}

namespace {

std::vector<std::string> observation_files(const std::string& dir) {
  if (!fs::is_directory(dir))
    throw ir::Error("--calib '" + dir + "' is not a folder: give a folder of observation files "
                    "(docs/observation.md)");
  std::vector<std::string> files;
  for (const fs::directory_entry& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  if (files.empty())
    throw ir::Error("--calib '" + dir + "' holds no observation files (*.json, "
                    "docs/observation.md)");
  return files;
}

}  // namespace

LoweredModel lower_to_inference(const LoweringArgs& args, const passes::PipelineOptions& pipeline) {
  LoweredModel out;
  out.hw = runtime::load_hardware_profile(args.hw);
  const runtime::HardwareProfile& hw = out.hw;
  out.weight_bits = args.weight_bits != 0 ? args.weight_bits : hw.weight_bits;
  out.membrane_bits = hw.membrane_bits;
  if (std::find(hw.allowed_weight_bits.begin(), hw.allowed_weight_bits.end(), out.weight_bits) ==
      hw.allowed_weight_bits.end()) {
    std::string allowed;
    for (int32_t b : hw.allowed_weight_bits) allowed += (allowed.empty() ? "" : ", ") + std::to_string(b);
    throw ir::Error("--weight-bits " + std::to_string(out.weight_bits) + " is not supported by "
                    "the '" + hw.name + "' profile: it allows " + allowed);
  }
  if (args.calib_dir.empty() && args.calib_count < 1)
    throw ir::Error("--calib-count must be at least 1");

  frontend::LoadedModel m = frontend::load_model(
      args.checkpoint, args.model.empty() ? std::nullopt : std::optional(args.model), args.strict,
      std::cerr);
  out.config = m.config;
  // The calibration observations: the pipeline measures attention orders on them, quantization
  // calibrates on them.
  if (args.calib_dir.empty()) {
    out.calibration = frontend::calibration_inputs(out.config, args.calib_seed, args.calib_count);
    for (int64_t i = 0; i < args.calib_count; ++i)
      out.calibration_sources.push_back("synthetic (calibration seed " +
                                        std::to_string(args.calib_seed) + ", #" +
                                        std::to_string(i + 1) + ")");
  } else {
    const runtime::ObservationSpec spec = observation_spec(out.config);
    const runtime::WordPiece vocabulary = runtime::default_vocabulary();
    for (const std::string& file : observation_files(args.calib_dir)) {
      out.calibration.push_back(runtime::bind_observation(runtime::load_observation(file, spec),
                                                          vocabulary, spec,
                                                          out.config.text_tokens));
      out.calibration_sources.push_back(file);
    }
  }
  passes::PipelineOptions measured = pipeline;
  for (const ir::Inputs& in : out.calibration)
    measured.observations.push_back(ir::select_inputs(m.graph, in));
  out.inference = passes::run_pipeline(std::move(m.graph), measured, &out.passes);
  for (ir::Inputs& in : out.calibration) in = ir::select_inputs(out.inference, std::move(in));
  return out;
}

ir::Graph lower_to_fixed_point(const LoweredModel& model) {
  passes::QuantizeOptions options;
  options.weight_bits = model.weight_bits;
  options.membrane_bits = model.membrane_bits;
  return passes::quantize(model.inference, options, model.calibration);
}

std::vector<ir::Inputs> evaluation_inputs(const LoweredModel& model, int64_t count) {
  // A seed no calibration set uses: the report measures held-out observations.
  std::vector<ir::Inputs> inputs = frontend::calibration_inputs(model.config, 424242, count);
  for (ir::Inputs& in : inputs) in = ir::select_inputs(model.inference, std::move(in));
  return inputs;
}

}  // namespace tools
