// The stages every command below `eval` needs: checkpoint -> inference form (the float pass
// pipeline) -> fixed-point form (quantize, calibrated), with the calibration observations.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "compiler/frontend/model_config.h"
#include "compiler/passes/pipeline.h"
#include "ir/graph.h"
#include "ir/interpreter.h"
#include "runtime/hardware_profile.h"

namespace tools {

struct LoweringArgs {
  std::string checkpoint;
  std::string model;
  bool strict = false;
  int weight_bits = 0;        // 0: the hardware profile's default width
  std::string hw = "tianjic";
  std::string calib_dir;      // observation files; empty: synthetic observations
  int64_t calib_count = 2;    // synthetic calibration observations
  uint64_t calib_seed = 7;
};

// Adds --model, --strict, --weight-bits, --calib, --calib-count to `cmd` (not --hw: each
// command says what the profile is for).
void add_lowering_options(CLI::App* cmd, LoweringArgs& args);

struct LoweredModel {
  frontend::ModelConfig config;
  ir::Graph inference;                   // float, after the pass pipeline
  std::vector<passes::PassReport> passes;
  runtime::HardwareProfile hw;           // the profile that set the widths
  int weight_bits = 8;
  int membrane_bits = 24;                // the profile's saturating width
  std::vector<ir::Inputs> calibration;   // bound graph inputs, one per observation
  std::vector<std::string> calibration_sources;  // file names, or "synthetic seed S"
};

// Loads the checkpoint and runs the pass pipeline (`pipeline` may set --dump-ir). The weight
// width is args.weight_bits, else the profile's; a width the profile does not allow is an
// ir::Error naming both.
LoweredModel lower_to_inference(const LoweringArgs& args, const passes::PipelineOptions& pipeline);

// The fixed-point form of `model.inference`, calibrated on `model.calibration`.
ir::Graph lower_to_fixed_point(const LoweredModel& model);

// Held-out synthetic observations (seeds other than the calibration's) for reports.
std::vector<ir::Inputs> evaluation_inputs(const LoweredModel& model, int64_t count);

}  // namespace tools
