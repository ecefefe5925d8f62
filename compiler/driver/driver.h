// The compile driver: checkpoint -> binary as one sequence of stages, each verified before the
// next runs and each able to dump what it produced (docs/compile-driver.md).
//
//   frontend    checkpoint + config -> training-form graph          verified: ir::verify_all
//   <each pass> the float passes of passes::pipeline_passes(), in order, each its own stage
//                                                                   verified: ir::verify_all
//   quantize    inference form -> fixed-point form                  verified: ir::verify_all and
//                                                                   the fixed-point attributes
//   partition   layers cut into tile slices, traffic edges          verified: the partition part
//                                                                   of runtime::check_core_map
//   place       chips assigned, the placer's tiles                  verified: the placement part
//   route       multicast trees                                     verified: check_core_map and
//                                                                   the design rules (drc.h)
//   codegen     the binary's bytes                                  verified: the loader's checks
//
// The calibration observations are made here (the folder's observation files, or synthetic
// ones) and handed to the passes that measure and to quantization; no stage makes its own.
// A NIR graph (docs/nir.md) comes without observations: quantize takes worst-case ranges and
// the partition a traffic profile at an assumed firing rate instead; its quantization report
// compares the weights as given with their codes and runs on seeded Poisson inputs.
// Tools parse options into CompileOptions, call compile and print what it returns.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "compiler/driver/stage_clock.h"
#include "compiler/frontend/load_model.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/nir_lower.h"
#include "compiler/mapping/map_model.h"
#include "compiler/passes/pipeline.h"
#include "compiler/passes/quantization_report.h"
#include "compiler/passes/weight_error.h"
#include "ir/graph.h"
#include "ir/interpreter.h"
#include "runtime/core_map.h"
#include "runtime/hardware_profile.h"
#include "runtime/program.h"

namespace codegen {
struct EncodedParameters;
}

namespace driver {

// Every stage name, in the order compile runs them: "frontend", the float passes by name,
// "quantize", "partition", "place", "route", "codegen".
const std::vector<std::string>& stage_names();

// ir::Error naming `option`, the unknown `stage` and every stage name when `stage` is none.
void require_stage(const std::string& stage, const std::string& option);

// What a stage produced, for a hook to look at (or, in tests, to alter before the verifier
// sees it): the graph (frontend, passes, quantize), the core map (partition, place, route) or
// the binary's bytes (codegen); the others are null.
struct StageOutput {
  ir::Graph* graph = nullptr;
  mapping::CoreMap* map = nullptr;
  std::string* binary = nullptr;
};

struct Calibration {
  std::string folder;  // observation files (*.json, docs/observation.md); empty: synthetic
  int64_t count = 2;   // synthetic observations when no folder is given
  uint64_t seed = 7;
};

// --max-latency: the latency in us of one chunk of a candidate binary (loaded and verified) on
// `observation`, the first calibration observation. The tool simulates it; the compiler does
// not run the simulator.
using LatencyProbe =
    std::function<double(const runtime::Program& program, const ir::Inputs& observation)>;

struct CompileOptions {
  std::string checkpoint;                 // .safetensors, or a NIR file (docs/nir.md)
  frontend::NirLowerOptions nir;          // how a NIR file is lowered (--dt, --timesteps, ...)
  // A NIR graph's traffic profile: every spike element fires with this probability per step
  // (assumed; mapping::uniform_traffic).
  double nir_firing_rate = 0.15;
  // A NIR graph's real-valued inputs are within |x| <= this bound (--input-bound): the worst-case
  // ranges quantize takes (passes::WorstCaseOptions::input_bound) start from it.
  double nir_input_bound = 1.0;
  std::string model;                      // a config name or path; empty: the checkpoint's
  bool strict = false;                    // unexpected checkpoint keys are an error
  std::ostream* warnings = nullptr;       // where unused-key warnings go (null: std::cerr)
  frontend::CheckpointKeyOptions keys;    // --state-dict-key, --allow-global, --rename
  std::string hw = "tianjic";             // a profile name in models/hw or a path
  int weight_bits = 0;                    // 0: the profile's default width
  Calibration calibration;
  std::string stop_after = "codegen";     // the last stage to run
  // The quantization report after quantize: held-out synthetic observations (0: no report; a
  // NIR graph: that many Poisson inputs, nir_report_inputs) and whether it also runs the
  // rounded-weights and float32 baselines.
  int64_t report_count = 0;
  bool report_baselines = true;
  mapping::MappingOptions mapping;        // strategy, chips, traffic, seed
  // > 0: the fewest chips (from the fewest that hold the weights up to max_chips) whose binary
  // `latency` puts at most this many us per chunk; mapping.chips must then be 0.
  double max_latency_us = 0;
  LatencyProbe latency;
  // Dumps: after the stage `dump_after` (empty: none), its output to `dump_path`: the graph in
  // ir::print's text, the core map as JSON (mapping/core_map_json.h), or for codegen the
  // binary's layout as JSON. Written atomically, after the stage's output is verified.
  std::string dump_after;
  std::string dump_path;
  // Called with each stage's name before it runs (a progress line).
  std::function<void(const std::string& stage)> before_stage;
  // Called after each stage runs and before its output is verified.
  std::function<void(const std::string& stage, StageOutput& output)> after_stage;
};

struct Compilation {
  frontend::ModelConfig config;           // a NIR graph: its name and T only
  std::optional<frontend::NirLowerOptions> nir;  // set for a graph lowered from a NIR file
  runtime::HardwareProfile hw;            // the profile that set the widths
  int weight_bits = 8;
  int membrane_bits = 24;                 // the profile's saturating width
  std::vector<ir::Inputs> calibration;    // bound graph inputs, one per observation
  std::vector<std::string> calibration_sources;  // file names, or "synthetic (...)"
  // Training form, then (after the passes) inference form; emptied when the mapping stages
  // start, which read only the fixed-point form.
  ir::Graph model;
  std::vector<passes::PassReport> passes;
  // The real values' ranges reassociate_attention's float runs recorded (real_ranges.h), which
  // quantize reuses; kept for quantize_at.
  passes::RealRanges ranges;
  // After quantize; emptied once codegen has emitted the binary, which holds it
  // (runtime::load_program_bytes(binary).graph gives it back), except under --max-latency.
  ir::Graph fixed;
  std::optional<passes::QuantizationReport> report;
  // A NIR graph: every synaptic layer's weight quantization error (made whatever report_count),
  // and what its report's inputs were (nir_report_inputs).
  std::vector<passes::WeightError> weight_errors;
  std::string report_inputs;
  mapping::CoreMap map;                   // after partition, then placed and routed
  mapping::PartitionSummary partition;    // the partition's budget, folds and predicted step
  std::string binary;                     // after codegen
  std::string last_stage;                 // the last stage that ran
  std::vector<std::pair<int32_t, double>> latency_search;  // --max-latency: (chips, us) tried
  // In the order run: every stage, and "calibration" (the observations), "traffic" (the traffic
  // profile the partition weighs, one fixed-point interpreter run) and "quantization_report".
  std::vector<StageTime> times;
};

// Runs the stages from "frontend" to options.stop_after, verifying each stage's output and
// dumping after options.dump_after. Every failure is an ir::Error: a bad option (naming it),
// a stage whose output does not verify ("stage partition left an invalid core map: ..."), or
// what the stage itself refuses (a model that does not fit, ...).
Compilation compile(const CompileOptions& options);

// The stages place, route and codegen on a map that is already partitioned, its traffic edges
// set (compile's map stopped after partition, or a compiled binary's map, whose placement and
// routes are replaced): the placed and routed map and the binary, each stage verified and
// dumped as compile does, up to options.stop_after when that is place or route (the options of
// the stages before partition and max_latency_us do not apply). Appends to `times` when given.
// `fixed` is a graph the quantize stage or the loader has verified: codegen does not verify it
// again before emitting (the loader checks the binary it emits).
struct Mapped {
  mapping::CoreMap map;
  std::string binary;
  runtime::Program program;  // the binary as the loader reads it back
};
// `parameters`, when given, are fixed's parameters encoded once (codegen::encode_parameters):
// codegen copies them instead of encoding them again (the same bytes), for a caller that emits
// one graph with several maps.
Mapped place_route_codegen(const ir::Graph& fixed, const runtime::HardwareProfile& hw,
                           mapping::CoreMap partitioned, const CompileOptions& options,
                           std::vector<StageTime>* times = nullptr,
                           const codegen::EncodedParameters* parameters = nullptr);

// The quantize stage again on a compile stopped after the float passes (`c.model` the inference
// form, its calibration and ranges kept), at `weight_bits` and `membrane_bits`: the fixed-point
// graph compile makes at those widths (the same calibration, the same recorded ranges),
// verified as the stage verifies it. For a sweep that quantizes one float graph at several
// widths. Throws ir::Error for a width the quantizer does not support.
ir::Graph quantize_at(const Compilation& c, const CompileOptions& options, int weight_bits,
                      int membrane_bits);

// A NIR graph's report inputs (docs/nir.md "Quantization report"): `count` Poisson inputs
// (input::poisson_inputs) of `rate` over graph.timesteps steps, seeds kNirReportSeed + k; a
// real-valued input takes spikes of height `input_bound` (the bound its grid was sized for).
constexpr uint64_t kNirReportSeed = 424242;
std::vector<ir::Inputs> nir_report_inputs(const ir::Graph& graph, double rate, double input_bound,
                                          int64_t count);

// Held-out synthetic observations (a seed no calibration uses) for reports, restricted to
// `graph`'s inputs.
std::vector<ir::Inputs> evaluation_inputs(const frontend::ModelConfig& config,
                                          const ir::Graph& graph, int64_t count);

}  // namespace driver
