// `neurotile sensitivity (FILE.ntb | CKPT) [--hw H] [--figures a,b,...] [--remap] [--json PATH]
// [--svg PATH] (--obs FILE | --synthetic --seed S)`: every figure of the hardware profile in turn
// at x0.5 and x2 (a flag flipped), the chunk re-simulated (sim/sensitivity.h); a tornado table of
// the changes in latency and in both energies, largest first, each figure marked when its source
// is an assumption; the same as JSON and as an SVG tornado chart (docs/sensitivity.md).
#include <chrono>
#include <cmath>
#include <filesystem>
#include <optional>
#include <unistd.h>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "compiler/driver/driver.h"
#include "compiler/frontend/model_config.h"
#include "compiler/mapping/map_model.h"
#include "compiler/mapping/placer.h"
#include "compiler/mapping/traffic.h"
#include "ir/error.h"
#include "ir/atomic_file.h"
#include "runtime/hardware_profile_fields.h"
#include "runtime/profile_sources.h"
#include "runtime/program.h"
#include "sim/sensitivity.h"
#include "tools/command.h"
#include "tools/lowering.h"
#include "tools/observation_input.h"
#include "tools/profile_variant.h"
#include "tools/report.h"
#include "tools/svg_tornado.h"

namespace tools {
namespace {

struct SensitivityArgs {
  LoweringArgs lowering;
  bool hw_given = false;
  std::vector<std::string> figures;
  bool remap = false;
  std::string strategy = "anneal";
  ObservationArgs obs;
  std::string json;
  std::string svg;
};

bool is_binary(const std::string& path) {
  return path.size() > 4 && path.compare(path.size() - 4, 4, ".ntb") == 0;
}

// The program to vary and where its profile's sources come from.
struct Subject {
  runtime::Program program;
  runtime::ProfileSources sources;
  std::string profile_json;  // the profile file's text (a checkpoint's compile), for --remap
};

Subject subject_of(const SensitivityArgs& a, ProgressLine& progress) {
  if (is_binary(a.lowering.checkpoint)) {
    progress.update("loading the binary", 0, 0);
    Subject s{runtime::load_program(a.lowering.checkpoint), {}, ""};
    if (a.hw_given && a.lowering.hw != s.program.profile.name)
      throw ir::Error(a.lowering.checkpoint + " was compiled for the '" + s.program.profile.name +
                      "' profile, not '" + a.lowering.hw + "'; give its checkpoint to map onto "
                      "another profile");
    s.sources = runtime::profile_sources(s.program.profile);
    return s;
  }
  driver::CompileOptions options = compile_options(a.lowering, "codegen");
  options.before_stage = [&progress](const std::string& stage) {
    progress.update("compiling: " + stage, 0, 0);
  };
  const driver::Compilation c = driver::compile(options);
  Subject s{runtime::load_program_bytes(c.binary, a.lowering.checkpoint), {}, c.hw.json_text};
  s.sources = runtime::profile_sources(c.hw);
  return s;
}

// Re-maps a binary's fixed-point graph for a varied profile, as `compare` re-places one: the
// graph is partitioned again under `traffic` (profiled once on the simulated observation),
// placed with `strategy`, routed and emitted. Its quantization stays the binary's, so the
// widths (weight_bits, membrane_bits) cannot be varied this way.
std::function<runtime::Program(const runtime::HardwareProfile&)> remap_binary_of(
    const ir::Graph& fixed, const mapping::TrafficProfile& traffic, const std::string& strategy,
    ProgressLine& progress) {
  return [&fixed, &traffic, strategy, &progress](const runtime::HardwareProfile& varied) {
    progress.update("re-mapping the binary's graph", 0, 0);
    mapping::PartitionOptions partition;  // the fewest chips, the default (balanced) folds
    mapping::CoreMap partitioned =
        mapping::partition_with_traffic(fixed, varied, partition, traffic);
    driver::CompileOptions options;
    options.mapping.strategy = strategy;
    return driver::place_route_codegen(fixed, varied, std::move(partitioned), options).program;
  };
}

// Recompiles the checkpoint for a varied profile: the profile is written to a scratch file the
// compile driver reads by path, removed afterwards.
std::function<runtime::Program(const runtime::HardwareProfile&)> remap_of(
    const SensitivityArgs& a, const std::string& profile_json, ProgressLine& progress) {
  return [&a, profile_json, &progress](const runtime::HardwareProfile& varied) {
    namespace fs = std::filesystem;
    const fs::path dir = fs::temp_directory_path() /
                         fmt::format("neurotile-sensitivity-{}", static_cast<long>(::getpid()));
    fs::create_directories(dir);
    const fs::path file = dir / (varied.name + ".json");
    ir::write_file_atomically(file.string(),
                              varied_profile_json(profile_json, varied, varied.name));
    LoweringArgs lowering = a.lowering;
    lowering.hw = file.string();
    driver::CompileOptions options = compile_options(lowering, "codegen");
    options.before_stage = [&progress](const std::string& stage) {
      progress.update("recompiling: " + stage, 0, 0);
    };
    std::string binary;
    try {
      binary = driver::compile(options).binary;
    } catch (...) {
      fs::remove_all(dir);
      throw;
    }
    fs::remove_all(dir);
    return runtime::load_program_bytes(binary, a.lowering.checkpoint);
  };
}

std::string change_text(double variant, double base) {
  const double c = sim::relative_change(variant, base);
  if (c == 0) return "0";
  return fmt::format("{:+.2f} %", 100.0 * c);
}

nlohmann::json figure_json(const sim::FigureSensitivity& f, const sim::ChunkFigures& base) {
  nlohmann::json variants = nlohmann::json::array();
  for (const sim::FigureVariant& v : f.variants) {
    if (!v.error.empty()) {
      variants.push_back({{"variant", v.label}, {"value", v.value}, {"error", v.error}});
      continue;
    }
    variants.push_back({{"variant", v.label},
                        {"value", v.value},
                        {"chips", v.chips},
                        {"latency_cycles", v.latency_cycles},
                        {"latency_us", v.latency_us},
                        {"paper_mj", v.paper_mj},
                        {"hardware_mj", v.hardware_mj},
                        {"latency_change", sim::relative_change(v.latency_us, base.latency_us)},
                        {"paper_change", sim::relative_change(v.paper_mj, base.paper_mj)},
                        {"per_action_mj", v.per_action_mj},
                        {"hardware_change", sim::relative_change(v.hardware_mj, base.hardware_mj)},
                        {"per_action_change",
                         sim::relative_change(v.per_action_mj, base.per_action_mj)}});
  }
  return {{"figure", f.field.key},
          {"unit", f.field.unit},
          {"value", f.base_value},
          {"assumed", f.assumed},
          {"reach", sim::figure_reach_name(f.reach)},
          {"status", sim::figure_status_name(f.status)},
          {"largest_change", sim::largest_effect(f, base)},
          {"variants", variants}};
}

// Figures that move a result by less than this (0.05 %) are left out of its chart (the table and
// the JSON keep them).
constexpr double kLeastDrawnChange = 5e-4;

// A tornado of one result (latency, hardware or paper energy): the varied figures that move it.
Tornado tornado_of(const std::string& id, const std::string& title,
                   const std::vector<std::string>& notes, const sim::SensitivityResult& r,
                   double sim::FigureVariant::*result, double base) {
  Tornado t{id, title, notes, {}};
  std::vector<std::pair<double, TornadoRow>> rows;
  for (const sim::FigureSensitivity& f : r.figures) {
    TornadoRow row;
    row.label = f.field.key;
    row.assumed = f.assumed;
    double most = 0;
    for (const sim::FigureVariant& v : f.variants) {
      if (!v.error.empty()) continue;
      const double c = sim::relative_change(v.*result, base);
      most = std::max(most, std::fabs(c));
      if (v.label == "x2") {
        row.high = c;
        row.has_high = true;
      } else {
        row.low = c;
        row.has_low = true;
      }
    }
    if (most < kLeastDrawnChange) continue;
    row.tooltip = fmt::format("{} = {} {}{}", f.field.key, f.base_value, f.field.unit,
                              f.assumed ? " (assumed)" : "");
    rows.emplace_back(most, row);
  }
  std::stable_sort(rows.begin(), rows.end(),
                   [](const auto& x, const auto& y) { return x.first > y.first; });
  for (auto& [most, row] : rows) t.rows.push_back(std::move(row));
  return t;
}

std::string tornado_svg(const sim::SensitivityResult& r, const std::string& title) {
  const std::vector<std::string> legend = {
      "blue: the figure x0.5 (a flag: flipped); orange: x2; red label and *: the figure's "
      "source is an assumption",
      "figures that move the result by less than 0.05 % are left out"};
  std::vector<Tornado> charts = {
      tornado_of("latency", "chunk latency", legend, r, &sim::FigureVariant::latency_us,
                 r.base.latency_us),
      tornado_of("hardware_energy", "hardware energy estimate", legend, r,
                 &sim::FigureVariant::hardware_mj, r.base.hardware_mj)};
  charts.push_back(tornado_of("per_action_energy",
                              "hardware energy estimate without chip-time (the static line)",
                              legend, r, &sim::FigureVariant::per_action_mj, r.base.per_action_mj));
  Tornado paper = tornado_of("paper_energy", "paper energy estimate", legend, r,
                             &sim::FigureVariant::paper_mj, r.base.paper_mj);
  if (!paper.rows.empty()) charts.push_back(std::move(paper));
  constexpr double kWidth = 900, kMargin = 16, kTitle = 30;
  double height = kMargin + kTitle;
  for (const Tornado& t : charts) height += tornado_height_px(t) + kMargin;
  SvgWriter svg(kWidth, height);
  svg.leaf("rect", {{"x", "0"}, {"y", "0"}, {"width", svg_number(kWidth)},
                    {"height", svg_number(height)}, {"fill", "#ffffff"}});
  svg.text("text", {{"x", svg_number(kMargin)}, {"y", svg_number(kMargin + 14)},
                    {"font-size", "16"}, {"font-weight", "bold"}},
           title);
  double y = kMargin + kTitle;
  for (const Tornado& t : charts)
    y += draw_tornado(svg, t, kMargin, y, kWidth - 2 * kMargin) + kMargin;
  return svg.str();
}

void run_sensitivity(const SensitivityArgs& a) {
  sim::check_figure_keys(a.figures);  // before any slow work
  (void)mapping::make_placer(a.strategy);
  if (!a.obs.synthetic && a.obs.obs_file.empty()) {
    SensitivityArgs copy = a;
    copy.obs.synthetic = true;
    return run_sensitivity(copy);
  }
  const auto start = std::chrono::steady_clock::now();
  ProgressLine progress;
  Subject subject = subject_of(a, progress);
  const runtime::HardwareProfile profile = subject.program.profile;
  const frontend::ModelConfig config = frontend::load_model_config(subject.program.graph.model);
  const input::Observation obs = load_observation_for(a.obs, config);
  const ir::Inputs inputs =
      ir::select_inputs(subject.program.graph, bind_for(obs, a.obs, config));
  const int32_t chips = subject.program.map.board.chips;
  const std::string model = subject.program.graph.model;

  sim::SensitivityOptions options;
  options.figures = a.figures;
  options.progress = [&progress](const std::string& stage, int64_t done, int64_t total) {
    progress.update(stage, done, total);
  };
  // A binary's re-maps keep its graph; the remap of its own profile tells the placement's share
  // of a mapping figure's change from the figure's.
  const bool remap_binary = a.remap && is_binary(a.lowering.checkpoint);
  mapping::TrafficProfile traffic;
  std::optional<sim::ChunkFigures> remapped_base;
  if (remap_binary) {
    progress.update("profiling the traffic", 0, 0);
    traffic = mapping::profile_traffic(subject.program.graph, {inputs});
    options.remap = remap_binary_of(subject.program.graph, traffic, a.strategy, progress);
    options.not_remapped = {"weight_bits", "membrane_bits"};
    const runtime::Program again = options.remap(profile);
    const sim::ChunkReport c = sim::simulate(again, inputs).first_chunk;
    double per_action_pj = 0;
    for (const sim::EnergyTerm& t : c.hardware_energy.terms)
      if (t.name != "static") per_action_pj += t.pj;
    remapped_base = sim::ChunkFigures{again.map.board.chips, c.timing.latency_cycles,
                                      c.latency_us, c.paper_energy.total_pj() * 1e-9,
                                      c.hardware_energy.total_pj() * 1e-9, per_action_pj * 1e-9};
  } else if (a.remap) {
    options.remap = remap_of(a, subject.profile_json, progress);
  }
  const sim::SensitivityResult r = sim::sensitivity(
      remap_binary ? runtime::Program(subject.program) : std::move(subject.program), inputs,
      subject.sources, options);
  progress.done();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  fmt::print("{} on {} chip(s) of the '{}' profile; instruction: \"{}\"\n{}\n",
             a.lowering.checkpoint, chips, profile.name, obs.instruction,
             runtime::assumed_summary(profile, subject.sources));
  fmt::print("as compiled: latency {} cycles = {:.1f} us, paper estimate {:.4f} mJ, hardware "
             "estimate {:.4f} mJ ({:.4f} mJ of it per-action, the rest chip-time)\n\n",
             r.base.latency_cycles, r.base.latency_us, r.base.paper_mj, r.base.hardware_mj,
             r.base.per_action_mj);
  if (remapped_base)
    fmt::print("re-mapped from the binary's graph with the profile as compiled ({} traffic "
               "profiled on this observation): {} chips, latency {:+.2f} %, hardware {:+.2f} %: "
               "a mapping figure's change carries this much of the placement's own\n\n",
               a.strategy, remapped_base->chips,
               100 * sim::relative_change(remapped_base->latency_us, r.base.latency_us),
               100 * sim::relative_change(remapped_base->hardware_mj, r.base.hardware_mj));
  Table table({"figure", "assumed", "value", "x0.5", "x2", "latency x0.5", "latency x2",
               "hardware x0.5", "hardware x2", "per-action x0.5", "per-action x2", "paper x0.5",
               "paper x2"});
  std::vector<std::string> needs_recompile, cannot_change, failed;
  for (const sim::FigureSensitivity& f : r.figures) {
    if (f.status == sim::FigureStatus::needs_recompile) {
      needs_recompile.push_back(f.field.key);
      continue;
    }
    if (f.status == sim::FigureStatus::cannot_change) {
      cannot_change.push_back(f.field.key);
      continue;
    }
    std::vector<std::string> row = {f.field.key, f.assumed ? "assumed" : "", f.base_value};
    row.resize(13);
    for (const sim::FigureVariant& v : f.variants) {
      const size_t c = v.label == "x2" ? 1 : 0;
      row[3 + c] = v.value;
      if (!v.error.empty()) {
        row[5 + c] = row[7 + c] = row[9 + c] = row[11 + c] = "no binary";
        failed.push_back(fmt::format("{} {} ({}): {}", f.field.key, v.label, v.value, v.error));
        continue;
      }
      row[5 + c] = change_text(v.latency_us, r.base.latency_us);
      row[7 + c] = change_text(v.hardware_mj, r.base.hardware_mj);
      row[9 + c] = change_text(v.per_action_mj, r.base.per_action_mj);
      row[11 + c] = change_text(v.paper_mj, r.base.paper_mj);
    }
    table.add(row);
  }
  fmt::print("the change of each result when one figure is halved or doubled (a flag flipped, in "
             "the x0.5 columns), largest first:\n{}",
             table.str());
  const auto list = [](const std::vector<std::string>& keys) {
    std::string out;
    for (const std::string& k : keys) out += (out.empty() ? "" : ", ") + k;
    return out;
  };
  if (!needs_recompile.empty())
    fmt::print("needs recompile (the compiler reads them; --remap, with the checkpoint for the "
               "widths): {}\n",
               list(needs_recompile));
  if (!cannot_change.empty())
    fmt::print("cannot change (a list, or a value no factor moves): {}\n", list(cannot_change));
  for (const std::string& f : failed) fmt::print("recompile failed: {}\n", f);
  fmt::print("{} functional run(s), {:.1f} s\n", r.functional_runs, seconds);

  nlohmann::json figures = nlohmann::json::array();
  for (const sim::FigureSensitivity& f : r.figures) figures.push_back(figure_json(f, r.base));
  nlohmann::json facts = {
      {"input", a.lowering.checkpoint},
      {"model", model},
      {"profile", profile.name},
      {"profile_figures", profile_figures_json(subject.sources)},
      {"chips", chips},
      {"instruction", obs.instruction},
      {"base", {{"latency_cycles", r.base.latency_cycles},
                {"latency_us", r.base.latency_us},
                {"paper_mj", r.base.paper_mj},
                {"hardware_mj", r.base.hardware_mj},
                {"per_action_mj", r.base.per_action_mj}}},
      {"figures", figures},
      {"functional_runs", r.functional_runs},
      {"seconds", seconds}};
  if (remapped_base)
    facts["remapped_base"] = {{"strategy", a.strategy},
                              {"chips", remapped_base->chips},
                              {"latency_cycles", remapped_base->latency_cycles},
                              {"latency_us", remapped_base->latency_us},
                              {"hardware_mj", remapped_base->hardware_mj},
                              {"per_action_mj", remapped_base->per_action_mj}};
  const std::string svg =
      a.svg.empty() ? "" : tornado_svg(r, fmt::format("{} on {} ({} chips): each profile figure "
                                                      "x0.5 and x2", model, profile.name, chips));
  write_json(a.json, facts);
  if (!a.svg.empty()) ir::write_file_atomically(a.svg, svg);
}

}  // namespace

void add_sensitivity_command(CLI::App& app) {
  auto args = std::make_shared<SensitivityArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sensitivity",
      "Each hardware-profile figure at x0.5 and x2, re-simulated: which figures the latency and "
      "energies depend on, and which of those are assumed");
  cmd->add_option("input", args->lowering.checkpoint,
                  "compiled binary (.ntb), or a checkpoint (.safetensors) to compile")
      ->required();
  add_lowering_options(cmd, args->lowering);
  cmd->add_option("--hw", args->lowering.hw, "hardware profile: a name in models/hw or a path "
                  "(default tianjic; a binary keeps its own)")
      ->each([args](const std::string&) { args->hw_given = true; });
  cmd->add_option("--figures", args->figures,
                  "only these figures, by profile key (clock_mhz, energy.hop_pj, ...)")
      ->delimiter(',');
  cmd->add_flag("--remap", args->remap,
                "vary the figures the compiler reads too: a checkpoint is recompiled per variant "
                "(slow); a binary's graph is re-partitioned, placed and routed (not the widths)");
  cmd->add_option("--strategy", args->strategy,
                  "placer of a binary's re-maps (default anneal, as compile)");
  add_observation_options(cmd, args->obs);
  cmd->add_option("--json", args->json, "also write the facts as JSON to this file");
  cmd->add_option("--svg", args->svg, "also draw the tornado charts into this SVG file");
  cmd->callback([args] { run_sensitivity(*args); });
}

}  // namespace tools
