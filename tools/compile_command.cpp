// `neurotile compile (CKPT [--model M] | NET.nir --dt S --timesteps T [--firing-rate R]
//  [--input-bound X])
//  [--hw H] [--weight-bits B] [--calib DIR]
//  [--emit=ir|ntb] -o FILE.{ir,ntb} [--strategy S] [--chips N | --max-latency US]
//  [--traffic profile|uniform]
//  [--dump-after=STAGE [--dump-path FILE]] [--export-quant FILE.safetensors]
//  [--import-quant FILE.safetensors] [--json PATH]`: the compile driver
// (compiler/driver/driver.h) from the checkpoint to the fixed-point graph (--emit=ir) or the
// binary, with the quantization report, and the fixed-point graph for a PyTorch twin
// (--export-quant; alone it stops after quantize), or from a fixed-point graph with fine-tuned
// weight codes (--import-quant); this file parses the options and prints the facts.
#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <map>

#include <fmt/core.h>

#include "compiler/codegen/fixed_point_export.h"
#include "compiler/driver/driver.h"
#include "compiler/mapping/placer.h"
#include "compiler/passes/quantization_report.h"
#include "ir/atomic_file.h"
#include "ir/error.h"
#include "ir/printer.h"
#include "runtime/program.h"
#include "sim/simulator.h"
#include "tools/command.h"
#include "tools/import_quant.h"
#include "tools/lowering.h"
#include "tools/mapping_report.h"
#include "tools/nir_quantization_report.h"
#include "tools/report.h"

namespace tools {
namespace {

struct CompileArgs {
  LoweringArgs lowering;
  std::string emit;  // ir or ntb; default from the output's extension
  std::string output;
  std::string strategy = "anneal";
  int32_t chips = 0;
  std::string traffic = "profile";
  std::string partition = "balanced";
  uint64_t seed = 1;
  double max_latency_us = 0;  // > 0: the fewest chips whose simulated chunk meets it
  std::string dump_after;
  std::string dump_ir;  // the older spelling of --dump-after
  std::string dump_path;
  std::string json;
  std::string export_quant;  // the fixed-point export file (docs/fixed-point-export.md)
  std::string import_quant;  // an export with fine-tuned weight codes (tools/import_quant.h)
  int64_t report_count = 1;
  bool baselines = true;  // the report also runs rounded weights alone and float32
  double input_bound = 1.0;  // a NIR graph's real-valued inputs: |x| <= this
};

nlohmann::json pass_table(const std::vector<passes::PassReport>& reports) {
  Table table({"pass", "ops before", "ops after", "params before", "params after",
               "MACs before", "MACs after"});
  nlohmann::json passes_json = nlohmann::json::array();
  for (const passes::PassReport& r : reports) {
    table.add({r.name, std::to_string(r.ops_before), std::to_string(r.ops_after),
               si(r.params_before), si(r.params_after), si(r.macs_before), si(r.macs_after)});
    passes_json.push_back({{"name", r.name}, {"ops_before", r.ops_before},
                           {"ops_after", r.ops_after}, {"params_before", r.params_before},
                           {"params_after", r.params_after}, {"macs_before", r.macs_before},
                           {"macs_after", r.macs_after}, {"notes", r.notes}});
  }
  fmt::print("{}", table.str());
  for (const passes::PassReport& r : reports)
    for (const std::string& note : r.notes) fmt::print("  {}: {}\n", r.name, note);
  return passes_json;
}

// The quantization report as a table (per module: the worst layer) and as JSON (every layer).
nlohmann::json quantization_table(const passes::QuantizationReport& r, int weight_bits) {
  std::map<std::string, const passes::LayerAgreement*> worst;  // module -> worst teacher-forced
  nlohmann::json layers = nlohmann::json::array();
  for (const passes::LayerAgreement& l : r.layers) {
    const passes::LayerAgreement*& w = worst[l.module];
    if (w == nullptr || l.teacher_forced < w->teacher_forced) w = &l;
    layers.push_back({{"name", l.name}, {"module", l.module}, {"op", l.op},
                      {"elements", l.elements}, {"teacher_forced", l.teacher_forced},
                      {"free_running", l.free_running}});
  }
  Table table({"module", "worst layer (teacher forced)", "teacher forced", "free running"});
  for (const auto& [module, l] : worst)
    table.add({module, l->name, percent(l->teacher_forced, 4), percent(l->free_running, 4)});
  fmt::print("\nquantization at {}-bit weights, spike agreement with the float form "
             "({} held-out observation(s)):\n{}", weight_bits, r.observations, table.str());
  fmt::print("min teacher forced {} ({}); end to end: min {}, action MAE {:.3g}, max error "
             "{:.3g}\n", percent(r.min_teacher_forced, 4), r.worst_teacher_forced,
             percent(r.min_free_running, 4), r.action_mae, r.action_max_error);
  nlohmann::json baselines = nlohmann::json::array();
  if (!r.baselines.empty()) {
    Table runs({"run", "against", "min agreement", "action MAE", "max error", "spike-exact runs"});
    const auto row = [&runs](const passes::EndToEnd& e) {
      runs.add({e.name, e.reference, percent(e.min_agreement, 4),
                fmt::format("{:.3g}", e.action_mae), fmt::format("{:.3g}", e.action_max_error),
                fmt::format("{} of {}", e.spike_exact_observations, e.observations)});
    };
    row({"fixed point", "float64", r.min_free_running, r.action_mae, r.action_max_error,
         r.spike_exact_observations, r.observations});
    for (const passes::EndToEnd& b : r.baselines) {
      row(b);
      baselines.push_back({{"name", b.name}, {"reference", b.reference},
                           {"spike_agreement_min", b.min_agreement}, {"action_mae", b.action_mae},
                           {"action_max_err", b.action_max_error},
                           {"spike_exact_observations", b.spike_exact_observations}});
    }
    fmt::print("end to end, free running, beside runs without this quantizer (one flipped spike "
               "decorrelates the rest of a run: docs/ir.md):\n{}", runs.str());
  }
  return {{"weight_bits", weight_bits},
          {"observations", r.observations},
          {"baselines", baselines},
          {"spike_agreement_min", r.min_teacher_forced},
          {"worst_layer", r.worst_teacher_forced},
          {"end_to_end", {{"spike_agreement_min", r.min_free_running},
                          {"spike_exact_observations", r.spike_exact_observations},
                          {"action_mae", r.action_mae},
                          {"action_max_err", r.action_max_error}}},
          {"layers", layers}};
}

double peak_memory_mib() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux reports KiB
}

// --max-latency: a candidate binary's latency, one chunk simulated on `observation`.
double simulated_latency(const runtime::Program& program, const ir::Inputs& observation,
                         ProgressLine& progress) {
  progress.update(fmt::format("--max-latency: simulating on {} chips", program.map.board.chips),
                  0, 0);
  return sim::simulate(program, observation).first_chunk.latency_us;
}

// --export-quant and --import-quant name a fixed-point export (docs/fixed-point-export.md).
void require_export_path(const std::string& flag, const std::string& path) {
  if (!path.ends_with(".safetensors"))
    throw ir::Error(flag + " " + path + ": the fixed-point export is a safetensors file (compile "
                    "--export-quant); give a path ending in .safetensors");
}

void run_compile(CompileArgs a) {
  const auto start = std::chrono::steady_clock::now();
  if (a.output.empty() && a.export_quant.empty())
    throw ir::Error("compile needs -o FILE.ir or -o FILE.ntb (or --export-quant FILE.safetensors "
                    "alone, which stops after quantize)");
  if (!a.export_quant.empty()) require_export_path("--export-quant", a.export_quant);
  if (!a.export_quant.empty() && a.export_quant == a.output)
    throw ir::Error("--export-quant and -o name the same file '" + a.output + "'; give two paths");
  if (a.emit.empty()) a.emit = a.output.ends_with(".ntb") ? "ntb" : "ir";
  if (a.output.empty() && a.emit == "ntb")
    throw ir::Error("--emit=ntb needs -o FILE.ntb, the binary's path");
  if (a.emit != "ir" && a.emit != "ntb")
    throw ir::Error("--emit=" + a.emit + " is unknown: use --emit=ir (the fixed-point graph as "
                    "text) or --emit=ntb (the binary)");
  if (a.traffic != "profile" && a.traffic != "uniform")
    throw ir::Error("--traffic must be profile or uniform, not '" + a.traffic + "'");
  if (a.report_count < 0) throw ir::Error("--report-count must be 0 or more");
  if (!a.dump_ir.empty() && !a.dump_after.empty())
    throw ir::Error("give --dump-after or --dump-ir, not both: --dump-ir=PASS is "
                    "--dump-after=PASS");
  driver::CompileOptions options =
      compile_options(a.lowering, a.emit == "ntb" ? "codegen" : "quantize");
  options.dump_after = a.dump_after.empty() ? a.dump_ir : a.dump_after;
  options.dump_path = a.dump_path.empty() && !options.dump_after.empty()
                          ? (a.output.empty() ? a.export_quant : a.output) + "." +
                                options.dump_after
                          : a.dump_path;
  options.report_count = a.report_count;
  options.report_baselines = a.baselines;
  options.nir_input_bound = a.input_bound;
  options.mapping.strategy = a.strategy;
  options.mapping.chips = a.chips;
  options.mapping.uniform_traffic = a.traffic == "uniform";
  options.mapping.allocation = mapping::fold_allocation_named(a.partition, "--partition");
  options.mapping.seed = a.seed;
  options.max_latency_us = a.max_latency_us;
  ProgressLine progress;
  options.before_stage = [&progress](const std::string& stage) {
    progress.update("compiling: " + stage, 0, 0);
  };
  if (a.max_latency_us > 0)
    options.latency = [&progress](const runtime::Program& program, const ir::Inputs& observation) {
      return simulated_latency(program, observation, progress);
    };
  if (!options.dump_after.empty())
    driver::require_stage(options.dump_after, a.dump_ir.empty() ? "--dump-after" : "--dump-ir");
  if (!a.import_quant.empty()) {
    require_export_path("--import-quant", a.import_quant);
    // The quantize stage's graph replaced before it is verified: every later stage, the
    // quantization report and the traffic profile see the imported codes.
    options.after_stage = [&a](const std::string& stage, driver::StageOutput& output) {
      if (stage == "quantize") *output.graph = import_fixed_point(a.import_quant, *output.graph);
    };
  }
  const driver::Compilation m = driver::compile(options);
  progress.done();
  const auto write_start = std::chrono::steady_clock::now();
  // The export first: it is the output that can still be refused (docs/fixed-point-export.md),
  // and then nothing is written. A binary's compile has handed its fixed-point graph to the
  // binary, which gives it back.
  nlohmann::json exported;
  if (!a.export_quant.empty()) {
    const bool released = !m.binary.empty() && m.fixed.nodes.empty();
    const ir::Graph fixed = released
        ? runtime::load_program_bytes(m.binary, "the emitted binary").graph
        : ir::Graph();
    const ir::Graph& graph = released ? fixed : m.fixed;
    codegen::write_fixed_point_export(a.export_quant, graph);
    exported = {{"path", a.export_quant},
                {"bytes", std::filesystem::file_size(a.export_quant)},
                {"tensors", graph.params.size()},
                {"nodes", graph.nodes.size()}};
  }
  if (!a.output.empty()) {
    if (m.binary.empty()) ir::write_file_atomically(a.output, ir::print(m.fixed));
    else ir::write_file_atomically(a.output, m.binary);
  }
  // Per stage: wall seconds, CPU seconds, the seconds of its verification, and the peak
  // resident memory when it ended.
  nlohmann::json stage_s = nlohmann::json::object();
  nlohmann::json stage_cpu_s = nlohmann::json::object();
  nlohmann::json stage_verify_s = nlohmann::json::object();
  nlohmann::json stage_peak_mib = nlohmann::json::object();
  for (const driver::StageTime& t : m.times) {
    stage_s[t.stage] = t.seconds;
    stage_cpu_s[t.stage] = t.cpu_seconds;
    stage_verify_s[t.stage] = t.verify_seconds;
    stage_peak_mib[t.stage] = t.peak_memory_mib;
  }
  stage_s["write"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - write_start).count();

  fmt::print("model {}: float pass pipeline\n", m.config.name);
  nlohmann::json facts = {{"model", m.config.name}, {"passes", pass_table(m.passes)}};
  nlohmann::json calib = nlohmann::json::array();
  for (const std::string& s : m.calibration_sources) calib.push_back(s);
  facts["calibration"] = calib;
  if (m.nir) facts["quantization"] = nir_quantization_report(m);
  else if (m.report) facts["quantization"] = quantization_table(*m.report, m.weight_bits);
  else facts["quantization"] = {{"weight_bits", m.weight_bits}};
  if (!m.latency_search.empty()) {
    std::string tried;
    for (const auto& [chips, us] : m.latency_search)
      tried += fmt::format("{}{} chips: {:.1f} us", tried.empty() ? "" : ", ", chips, us);
    fmt::print(stderr, "--max-latency {:.1f} us: {} (chosen: {} chips)\n", a.max_latency_us,
               tried, m.map.board.chips);
  }
  if (!m.binary.empty()) {
    const nlohmann::json mapped = report_mapping(m.map, m.hw);
    for (const auto& [key, value] : mapped.items()) facts[key] = value;
    const mapping::PartitionSummary& p = m.partition;
    fmt::print("\npartition '{}': {} tiles on {} chip(s) ({} at the largest folds); the most "
               "predicted busy time of one tile per chunk {:.0f} cycles ({})\n",
               mapping::fold_allocation_name(p.allocation), p.tiles, p.chips, p.folded_min_tiles,
               p.predicted_busy_cycles, p.predicted_busy_layer);
    facts["partition"] = {{"allocation", mapping::fold_allocation_name(p.allocation)},
                          {"chips", p.chips},
                          {"tiles", p.tiles},
                          {"folded_min_tiles", p.folded_min_tiles},
                          {"unfolded_tiles", p.unfolded_tiles},
                          {"predicted_busy_cycles", p.predicted_busy_cycles},
                          {"predicted_busy_layer", p.predicted_busy_layer}};
  }
  const runtime::ProfileSources sources = runtime::profile_sources(m.hw);
  fmt::print("\n{}\n", runtime::assumed_summary(m.hw, sources));
  facts["profile_figures"] = profile_figures_json(sources);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  facts["compile_s"] = seconds;
  facts["stage_s"] = stage_s;
  facts["stage_cpu_s"] = stage_cpu_s;
  facts["stage_verify_s"] = stage_verify_s;
  facts["stage_peak_mib"] = stage_peak_mib;
  facts["compile_cpu_s"] = driver::process_cpu_seconds();
  facts["peak_memory_mib"] = peak_memory_mib();
  if (!exported.is_null()) facts["export_quant"] = exported;
  std::string wrote;
  if (!a.output.empty())
    wrote = fmt::format("the {} to {}", m.binary.empty() ? "fixed-point graph" : "binary",
                        a.output);
  if (!a.export_quant.empty())
    wrote += fmt::format("{}the fixed-point export ({} tensors, {} bytes) to {}",
                         wrote.empty() ? "" : ", ", exported["tensors"].get<size_t>(),
                         exported["bytes"].get<uintmax_t>(), a.export_quant);
  if (!options.dump_after.empty())
    wrote += " and the " + options.dump_after + " stage's output to " + options.dump_path;
  fmt::print("\nwrote {} ({:.1f} s, peak memory {:.0f} MiB)\n", wrote, seconds,
             peak_memory_mib());
  write_json(a.json, facts);
}

}  // namespace

void add_compile_command(CLI::App& app) {
  auto args = std::make_shared<CompileArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compile", "Fold BN, gamma, transforms and scales, then quantize to fixed point");
  cmd->add_option("checkpoint", args->lowering.checkpoint,
                  "checkpoint (.safetensors) or NIR graph (.nir)")->required();
  add_lowering_options(cmd, args->lowering);
  cmd->add_option("--firing-rate", args->lowering.firing_rate,
                  "NIR graph: the firing rate assumed for the traffic profile and the rate of "
                  "the quantization report's Poisson inputs (default 0.15, assumed; it has no "
                  "calibration observations)");
  cmd->add_option("--input-bound", args->input_bound,
                  "NIR graph: the largest |x| of a real-valued graph input, which its worst-case "
                  "grids are sized for (default 1)");
  cmd->add_option("--hw", args->lowering.hw, "hardware profile: a name in models/hw or a path "
                  "(default tianjic); sets the weight and membrane widths");
  cmd->add_option("--emit", args->emit, "ir (the fixed-point graph as text) or ntb (the binary); "
                  "default from the -o extension");
  cmd->add_option("--strategy", args->strategy,
                  "placer: " + mapping::placer_names_joined(", ") + " (default anneal)");
  cmd->add_option("--chips", args->chips,
                  "chips to map onto (default: the fewest that hold every weight)");
  cmd->add_option("--traffic", args->traffic,
                  "placement weights: profile (the fixed-point interpreter on a calibration "
                  "observation, default) or uniform");
  cmd->add_option("--partition", args->partition,
                  "how folds share the tiles: balanced (the least predicted bulk-synchronous "
                  "step time, default) or memory (the smallest folds that fit)");
  cmd->add_option("--seed", args->seed, "seed of chip assignment and placement (default 1)");
  cmd->add_option("--max-latency", args->max_latency_us,
                  "microseconds per chunk: the fewest chips whose simulated chunk meets it "
                  "(instead of --chips)");
  cmd->add_option("-o,--output", args->output, "output file");
  std::string stages;
  for (const std::string& s : driver::stage_names()) stages += (stages.empty() ? "" : ", ") + s;
  cmd->add_option("--dump-after", args->dump_after,
                  "also write what this stage produced: the graph as text (frontend, a pass, "
                  "quantize), the core map as JSON (partition, place, route) or the binary's "
                  "layout as JSON (codegen); stages: " + stages);
  cmd->add_option("--dump-ir", args->dump_ir, "the same as --dump-after (its older name)");
  cmd->add_option("--dump-path", args->dump_path,
                  "where --dump-after writes (default OUTPUT.STAGE)");
  cmd->add_option("--report-count", args->report_count,
                  "held-out observations for the quantization report (default 1, 0: none; a "
                  "NIR graph: seeded Poisson inputs at --firing-rate)");
  cmd->add_flag("--baselines,!--no-baselines", args->baselines,
                "the report also runs the float graph with rounded weights and in float32, to "
                "tell the quantizer's error from the model's sensitivity (default on; on libero "
                "they add about 30 s and 1 GiB)");
  cmd->add_option("--export-quant", args->export_quant,
                  "also write the fixed-point graph (weight codes, scales, requantization, "
                  "thresholds, every out_scale) as FILE.safetensors for a PyTorch twin "
                  "(docs/fixed-point-export.md); without -o the compile stops after quantize");
  cmd->add_option("--import-quant", args->import_quant,
                  "compile this fixed-point export (FILE.safetensors, an --export-quant of the "
                  "same model with fine-tuned conv2d/linear weight codes, models/torch/qat.py) "
                  "in place of the quantize stage's graph "
                  "(docs/quantization-aware-training.md)");
  cmd->add_option("--json", args->json, "also write the facts as JSON to this file");
  cmd->callback([args] { run_compile(*args); });
}

}  // namespace tools
