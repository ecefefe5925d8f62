#include "compiler/driver/driver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <utility>

#include <fmt/core.h>

#include "compiler/codegen/emit_binary.h"
#include "compiler/driver/calibration.h"
#include "compiler/driver/stage_dump.h"
#include "compiler/frontend/load_model.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/mapping/drc.h"
#include "compiler/mapping/router.h"
#include "compiler/passes/quantize.h"
#include "compiler/passes/worst_case_ranges.h"
#include "input/poisson_spikes.h"
#include "ir/atomic_file.h"
#include "ir/error.h"
#include "ir/verifier.h"
#include "runtime/program_check.h"

namespace driver {
namespace {

constexpr const char* kMappingStages[] = {"partition", "place", "route", "codegen"};

int64_t stage_index(const std::string& stage) {
  const std::vector<std::string>& names = stage_names();
  return std::find(names.begin(), names.end(), stage) - names.begin();
}

// Throws "stage S left an invalid WHAT: ..." when `check` throws or returns problems.
void verified(const std::string& stage, const char* what, const std::function<void()>& check) {
  try {
    check();
  } catch (const ir::Error& e) {
    throw ir::Error("stage " + stage + " left an invalid " + what + ": " + e.what());
  }
}

void verify_graph(const ir::Graph& graph) {
  const std::vector<std::string> problems = ir::verify_all(graph);
  if (!problems.empty())
    throw ir::Error(problems.front() +
                    (problems.size() > 1 ? " (and " + std::to_string(problems.size() - 1) + " more)"
                                         : std::string()));
}

// Runs the stages of one compile: each through `run`, which times it, calls the hooks, has its
// output verified and writes the dump.
class Stages {
 public:
  Stages(const CompileOptions& options, std::vector<StageTime>* times)
      : options_(options), times_(times) {}

  // `body` runs the stage; `check` verifies `output` (throwing ir::Error); the dump is
  // `dump()` when given, else dump_text(output).
  void run(const std::string& stage, const std::function<void()>& body, StageOutput output,
           const char* what, const std::function<void()>& check,
           const std::function<std::string()>& dump = {}) {
    if (options_.before_stage) options_.before_stage(stage);
    const StageClock clock(stage);
    body();
    if (options_.after_stage) options_.after_stage(stage, output);
    const auto verify_start = std::chrono::steady_clock::now();
    verified(stage, what, check);
    const double verify_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - verify_start).count();
    if (times_ != nullptr) times_->push_back(clock.stop(verify_s));
    if (options_.dump_after == stage)
      ir::write_file_atomically(options_.dump_path, dump ? dump() : dump_text(output));
  }

 private:
  const CompileOptions& options_;
  std::vector<StageTime>* times_;
};

// place, route and codegen, or up to `last` when it is place or route. `release`, when given,
// is emptied once codegen has emitted the binary (it is `fixed`, which the binary now holds):
// the loader's check then never has both copies of the weights beside the binary.
Mapped map_stages(Stages& stages, const ir::Graph& fixed, const runtime::HardwareProfile& hw,
                  mapping::CoreMap map, const mapping::MappingOptions& options,
                  const std::string& last, ir::Graph* release = nullptr,
                  const codegen::EncodedParameters* parameters = nullptr) {
  Mapped out;
  out.map = std::move(map);
  mapping::CoreMap& m = out.map;
  runtime::Program& loaded = out.program;
  stages.run("place", [&] { mapping::place(m, hw, options); }, {nullptr, &m, nullptr},
             "core map", [&] {
               runtime::check_partitioned_map(m, fixed, hw);
               runtime::check_placement(m);
             });
  if (last == "place") return out;
  stages.run("route", [&] { m.routes = mapping::route(m); }, {nullptr, &m, nullptr}, "core map",
             [&] {
               runtime::check_core_map(m, fixed, hw);
               mapping::require_design_rules(m, hw);
             });
  if (last == "route") return out;
  // The graph was verified by quantize (or the loader) and the map by route, neither changed
  // since: the emitter need not verify them again; the loader checks what it wrote.
  stages.run("codegen",
             [&] {
               out.binary = parameters != nullptr
                                ? codegen::emit_checked_binary(fixed, hw, m, *parameters)
                                : codegen::emit_checked_binary(fixed, hw, m);
               if (release != nullptr) *release = ir::Graph();
             },
             {nullptr, nullptr, &out.binary}, "binary",
             [&] { loaded = runtime::load_program_bytes(out.binary, "the emitted binary"); },
             [&] { return binary_dump_text(out.binary, loaded); });
  return out;
}

// compile's place, route and codegen: the fixed-point graph is emptied once the binary holds it.
Mapped place_route_codegen_releasing(Compilation& c, const CompileOptions& options) {
  Stages stages(options, &c.times);
  return map_stages(stages, c.fixed, c.hw, std::move(c.map), options.mapping, options.stop_after,
                    &c.fixed);
}

void partition_stage(Stages& stages, Compilation& c, const mapping::MappingOptions& mapping,
                     const mapping::TrafficProfile& traffic) {
  mapping::PartitionOptions options;
  options.chips = mapping.chips;
  options.allocation = mapping.allocation;
  stages.run("partition",
             [&] {
               c.map = mapping::partition_with_traffic(c.fixed, c.hw, options, traffic,
                                                       &c.partition);
             },
             {nullptr, &c.map, nullptr}, "core map",
             [&] { runtime::check_partitioned_map(c.map, c.fixed, c.hw); });
}

// --max-latency: from the fewest chips that hold the weights upward, the first mapping whose
// binary's latency meets the bound. More chips fold less, so latency falls as chips are added.
void fewest_chips_within(Stages& stages, Compilation& c, const CompileOptions& o,
                         const mapping::TrafficProfile& traffic) {
  mapping::PartitionSummary need;
  mapping::partition(c.fixed, c.hw, {}, &need);
  std::string tried;
  mapping::MappingOptions options = o.mapping;
  for (int32_t chips = need.chips; chips <= c.hw.max_chips;
       chips = std::max(chips + 1, chips * 5 / 4)) {
    options.chips = chips;
    partition_stage(stages, c, options, traffic);
    Mapped mapped = map_stages(stages, c.fixed, c.hw, std::move(c.map), options, "codegen");
    const double latency_us = o.latency(mapped.program, c.calibration.front());
    c.latency_search.push_back({chips, latency_us});
    tried += fmt::format("{}{} chips: {:.1f} us", tried.empty() ? "" : ", ", chips, latency_us);
    c.map = std::move(mapped.map);
    if (latency_us <= o.max_latency_us) {
      c.binary = std::move(mapped.binary);
      return;
    }
  }
  throw ir::Error(fmt::format("no board of up to max_chips = {} chips of the '{}' profile meets "
                              "--max-latency {:.1f} us ({}); allow a longer latency or use "
                              "another profile",
                              c.hw.max_chips, c.hw.name, o.max_latency_us, tried));
}

void check_options(const CompileOptions& o) {
  require_stage(o.stop_after, "stop_after");
  if (!o.dump_after.empty()) {
    require_stage(o.dump_after, "--dump-after");
    if (stage_index(o.dump_after) > stage_index(o.stop_after))
      throw ir::Error("--dump-after=" + o.dump_after + " names a stage this compile does not "
                      "run: it stops after " + o.stop_after + " (an IR output stops after "
                      "quantize; emit a binary to run the mapping stages)");
    if (o.dump_path.empty())
      throw ir::Error("dumping after '" + o.dump_after + "' needs a file to write it to; give a "
                      "dump path");
  }
  if (o.calibration.folder.empty() && o.calibration.count < 1)
    throw ir::Error("--calib-count must be at least 1");
  if (o.max_latency_us < 0) throw ir::Error("--max-latency must be a positive number of us");
  if (o.max_latency_us > 0 && o.mapping.chips > 0)
    throw ir::Error("give --chips or --max-latency, not both: --max-latency picks the chips");
  if (o.max_latency_us > 0 && !o.latency)
    throw ir::Error("--max-latency needs a way to measure a binary's latency");
  if (!(o.nir_firing_rate >= 0 && o.nir_firing_rate <= 1))
    throw ir::Error("--firing-rate must be in [0, 1], got " + std::to_string(o.nir_firing_rate));
  if (!(o.nir_input_bound > 0) || !std::isfinite(o.nir_input_bound))
    throw ir::Error("--input-bound must be a positive number (the largest |x| of a real-valued "
                    "graph input), got " + std::to_string(o.nir_input_bound));
}

// A checkpoint's inference form quantized on its calibration observations and the recorded
// ranges; a NIR graph's on its worst-case ranges.
ir::Graph quantize_form(const Compilation& c, const CompileOptions& o,
                        const passes::QuantizeOptions& options, const passes::RealRanges& measured) {
  if (!c.nir) return passes::quantize(c.model, options, c.calibration, &measured);
  passes::WorstCaseOptions bounds;
  bounds.input_bound = o.nir_input_bound;
  const passes::RealRanges worst = passes::worst_case_ranges(c.model, bounds);
  return passes::quantize(c.model, options, {}, &worst);
}

void verify_fixed(const ir::Graph& fixed) {
  verify_graph(fixed);
  runtime::check_fixed_point_attributes(fixed);
}

// What a compile calibrates on: observations (a checkpoint's model), or, for a NIR graph, which
// comes without any (docs/nir.md, "Fixed-point form"), nothing: the passes measure nothing,
// quantize takes worst-case ranges of the inference form (from --input-bound), the report runs
// on seeded Poisson inputs and the partition weighs traffic at the assumed firing rate. The
// one place the two kinds of graph part ways.
struct Calibrator {
  const CompileOptions& o;
  Compilation& c;

  std::vector<ir::Inputs> observations() {
    if (c.nir) {
      if (o.max_latency_us > 0)
        throw ir::Error("--max-latency simulates the first calibration observation; a NIR graph "
                        "has none: give --chips instead");
      c.calibration_sources.push_back("none (a NIR graph: worst-case ranges)");
      return {};
    }
    CalibrationSet calibration = calibration_set(c.config, o.calibration);
    c.calibration_sources = std::move(calibration.sources);
    std::vector<ir::Inputs> observations;
    for (const ir::Inputs& in : calibration.inputs)
      observations.push_back(ir::select_inputs(c.model, in));
    c.calibration = std::move(calibration.inputs);
    return observations;
  }

  ir::Graph quantize(const passes::QuantizeOptions& options, const passes::RealRanges& measured) {
    return quantize_form(c, o, options, measured);
  }

  // After quantize: a NIR graph's weight errors, and the report when report_count > 0, on
  // held-out observations or, for a NIR graph, on seeded Poisson inputs.
  void report() {
    if (!c.nir && o.report_count == 0) return;
    const StageClock clock("quantization_report");
    std::vector<ir::Inputs> inputs;
    if (c.nir) {
      c.weight_errors = passes::weight_errors(c.model, c.fixed);
      inputs = nir_report_inputs(c.model, o.nir_firing_rate, o.nir_input_bound, o.report_count);
      const uint64_t last = kNirReportSeed + static_cast<uint64_t>(o.report_count) - 1;
      if (!inputs.empty())
        c.report_inputs = fmt::format("{} Poisson input(s) at rate {} over {} step(s), {}",
                                      o.report_count, o.nir_firing_rate, c.model.timesteps,
                                      last == kNirReportSeed
                                          ? fmt::format("seed {}", last)
                                          : fmt::format("seeds {} to {}", kNirReportSeed, last));
    } else {
      inputs = evaluation_inputs(c.config, c.model, o.report_count);
    }
    if (!inputs.empty()) {
      passes::ReportOptions options;
      options.baseline_weight_bits = o.report_baselines ? c.weight_bits : 0;
      c.report = passes::report_quantization(c.model, c.fixed, inputs, options);
    }
    c.times.push_back(clock.stop());
  }

  mapping::TrafficProfile traffic() const {
    if (c.nir) return mapping::uniform_traffic(c.fixed, o.nir_firing_rate);
    return o.mapping.uniform_traffic ? mapping::uniform_traffic(c.fixed)
                                     : mapping::profile_traffic(c.fixed, {c.calibration.front()});
  }
};

void set_widths(Compilation& c, const CompileOptions& o) {
  c.hw = runtime::load_hardware_profile(o.hw);
  const runtime::HardwareProfile& hw = c.hw;
  c.weight_bits = o.weight_bits != 0 ? o.weight_bits : hw.weight_bits;
  c.membrane_bits = hw.membrane_bits;
  if (std::find(hw.allowed_weight_bits.begin(), hw.allowed_weight_bits.end(), c.weight_bits) ==
      hw.allowed_weight_bits.end()) {
    std::string allowed;
    for (int32_t b : hw.allowed_weight_bits) allowed += (allowed.empty() ? "" : ", ") + std::to_string(b);
    throw ir::Error("--weight-bits " + std::to_string(c.weight_bits) + " is not supported by "
                    "the '" + hw.name + "' profile: it allows " + allowed);
  }
}

}  // namespace

const std::vector<std::string>& stage_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> all{"frontend"};
    for (const passes::Pass& p : passes::pipeline_passes()) all.push_back(p.name);
    all.push_back("quantize");
    for (const char* s : kMappingStages) all.push_back(s);
    return all;
  }();
  return names;
}

void require_stage(const std::string& stage, const std::string& option) {
  if (stage_index(stage) < static_cast<int64_t>(stage_names().size())) return;
  std::string names;
  for (const std::string& s : stage_names()) names += (names.empty() ? "" : ", ") + s;
  throw ir::Error(option + " names the stage '" + stage + "', which the compiler does not have; "
                  "use one of: " + names);
}

Compilation compile(const CompileOptions& o) {
  check_options(o);
  Compilation c;
  set_widths(c, o);
  Stages stages(o, &c.times);
  const auto stop = [&](const std::string& stage) {
    c.last_stage = stage;
    return stage == o.stop_after;
  };

  stages.run("frontend", [&] {
        frontend::LoadedModel m = frontend::load_model(
            o.checkpoint, o.model.empty() ? std::nullopt : std::optional(o.model), o.strict,
            o.warnings != nullptr ? *o.warnings : std::cerr, o.nir, o.keys);
        c.config = std::move(m.config);
        c.model = std::move(m.graph);
        c.nir = m.nir;
      }, {&c.model, nullptr, nullptr}, "graph", [&] { verify_graph(c.model); });
  if (stop("frontend")) return c;

  // The calibration observations: the passes measure attention orders on them, quantization
  // calibrates on them, traffic is profiled on the first.
  Calibrator calibrator{o, c};
  const StageClock calibration_clock("calibration");
  const std::vector<ir::Inputs> observations = calibrator.observations();
  c.times.push_back(calibration_clock.stop());
  // The real values' ranges reassociate_attention's float runs record, for quantize to reuse.
  passes::RealRanges& ranges = c.ranges;
  for (const passes::Pass& pass : passes::pipeline_passes()) {
    passes::PassReport report;
    stages.run(pass.name, [&] {
          c.model = passes::run_pass(pass, std::move(c.model), observations, report, &ranges);
        }, {&c.model, nullptr, nullptr}, "graph", [&] { verify_graph(c.model); });
    c.passes.push_back(std::move(report));
    if (pass.name == o.stop_after) break;
  }
  for (ir::Inputs& in : c.calibration) in = ir::select_inputs(c.model, std::move(in));
  if (stop(c.passes.back().name)) return c;

  stages.run("quantize", [&] {
        passes::QuantizeOptions options;
        options.weight_bits = c.weight_bits;
        options.membrane_bits = c.membrane_bits;
        c.fixed = calibrator.quantize(options, ranges);
      }, {&c.fixed, nullptr, nullptr}, "graph", [&] { verify_fixed(c.fixed); });
  calibrator.report();
  if (stop("quantize")) return c;
  c.model = ir::Graph();  // the mapping stages read the fixed-point form only: free the float one

  const StageClock traffic_clock("traffic");
  const mapping::TrafficProfile traffic = calibrator.traffic();
  c.times.push_back(traffic_clock.stop());
  if (o.max_latency_us > 0 && o.stop_after == "codegen") {
    fewest_chips_within(stages, c, o, traffic);
    c.last_stage = "codegen";
    return c;
  }
  partition_stage(stages, c, o.mapping, traffic);
  if (stop("partition")) return c;
  Mapped mapped = place_route_codegen_releasing(c, o);
  c.map = std::move(mapped.map);
  c.binary = std::move(mapped.binary);
  c.last_stage = o.stop_after;
  return c;
}

Mapped place_route_codegen(const ir::Graph& fixed, const runtime::HardwareProfile& hw,
                           mapping::CoreMap partitioned, const CompileOptions& options,
                           std::vector<StageTime>* times,
                           const codegen::EncodedParameters* parameters) {
  Stages stages(options, times);
  return map_stages(stages, fixed, hw, std::move(partitioned), options.mapping, options.stop_after,
                    nullptr, parameters);
}

ir::Graph quantize_at(const Compilation& c, const CompileOptions& options, int weight_bits,
                      int membrane_bits) {
  passes::QuantizeOptions q;
  q.weight_bits = weight_bits;
  q.membrane_bits = membrane_bits;
  ir::Graph fixed = quantize_form(c, options, q, c.ranges);
  verified("quantize", "graph", [&] { verify_fixed(fixed); });
  return fixed;
}

std::vector<ir::Inputs> nir_report_inputs(const ir::Graph& graph, double rate, double input_bound,
                                          int64_t count) {
  std::vector<ir::Inputs> inputs;
  for (int64_t k = 0; k < count; ++k) {
    ir::Inputs in = input::poisson_inputs(graph, rate, kNirReportSeed + static_cast<uint64_t>(k),
                                          graph.timesteps);
    for (ir::ValueId id : graph.inputs) {
      const ir::Value& v = graph.value(id);
      if (v.domain != ir::Domain::real) continue;
      for (double& x : in.at(v.name).data) x *= input_bound;
    }
    inputs.push_back(std::move(in));
  }
  return inputs;
}

std::vector<ir::Inputs> evaluation_inputs(const frontend::ModelConfig& config,
                                          const ir::Graph& graph, int64_t count) {
  // A seed no calibration set uses: the report measures held-out observations.
  std::vector<ir::Inputs> inputs = frontend::calibration_inputs(config, 424242, count);
  for (ir::Inputs& in : inputs) in = ir::select_inputs(graph, std::move(in));
  return inputs;
}

}  // namespace driver
