// `neurotile view (FILE.ntb | SIM.json | RESULTS.jsonl) -o FILE.svg [--json PATH]`: one
// self-contained SVG of a compiled binary: its core map by module, the traffic on every link
// (predicted for a binary, simulated for the JSON of `simulate --json`) and per-module bars;
// prints the per-module figures it drew. docs/view.md explains how to read the picture. A
// sweep's results file (docs/design-space.md) is drawn as its latency-energy scatter and front.
#include <algorithm>
#include <map>

#include <fmt/core.h>

#include "ir/atomic_file.h"
#include "tools/command.h"
#include "tools/report.h"
#include "tools/svg_module_figures.h"
#include "tools/svg_palette.h"
#include "tools/svg_view.h"
#include "tools/svg_view_input.h"
#include "tools/sweep/sweep_report.h"

namespace tools {
namespace {

struct ViewArgs {
  std::string input;
  std::string output;
  std::string json;
};

// The links drawn (those that carried flits) and their range.
nlohmann::json links_json(const ViewInput& view) {
  int64_t drawn = 0, interchip = 0;
  double min_flits = 0, max_flits = 0;
  for (const LinkFlits& l : view.links) {
    if (!(l.flits > 0)) continue;
    min_flits = drawn == 0 ? l.flits : std::min(min_flits, l.flits);
    max_flits = std::max(max_flits, l.flits);
    ++drawn;
    interchip += l.link.interchip;
  }
  return {{"loads", view.simulation ? "simulated" : "predicted"},
          {"drawn", drawn},
          {"interchip_drawn", interchip},
          {"without_flits", static_cast<int64_t>(view.links.size()) - drawn},
          {"min_flits", min_flits},
          {"max_flits", max_flits}};
}

// A sweep's results: the scatter, and the front as a table.
void run_sweep_view(const ViewArgs& a) {
  const sweep::SweepResults r = sweep::load_sweep_results(a.input);
  const std::vector<sweep::FrontPoint> front = sweep::sweep_front(r);
  ir::write_file_atomically(a.output, sweep::render_sweep_svg(r, front, sweep::sweep_title(r)));
  fmt::print("{}: {} points, {} on the Pareto front over (latency, hardware energy, chips) -> "
             "{}\n{}",
             a.input, r.points.size(), front.size(), a.output, sweep::front_table(r, front, {}));
  write_json(a.json, {{"input", a.input}, {"svg", a.output}, {"points", r.points.size()},
                      {"front", sweep::front_json(r, front, {})}});
}

void run_view(const ViewArgs& a) {
  if (a.input.ends_with(".jsonl")) return run_sweep_view(a);
  const ViewInput view = load_view_input(a.input);
  ir::write_file_atomically(a.output, render_view_svg(view));

  const mapping::CoreMap& map = view.program.map;
  std::map<std::string, int64_t> tiles;
  for (const mapping::Layer& l : map.layers)
    tiles[l.module] += static_cast<int64_t>(l.slices.size());
  const std::vector<BarChart> charts = module_charts(view);
  std::vector<std::string> header{"module", "colour", "tiles"};
  for (const BarChart& c : charts)
    if (c.column != "tiles") header.push_back(c.column);
  Table table(header);
  nlohmann::json modules = nlohmann::json::array();
  const std::vector<std::string> names = modules_of(map);
  for (size_t m = 0; m < names.size(); ++m) {
    std::vector<std::string> row{names[m], module_colour(names[m]),
                                 std::to_string(tiles[names[m]])};
    nlohmann::json figures = nlohmann::json::object();
    for (const BarChart& c : charts) {
      if (m >= c.bars.size()) continue;
      if (c.column != "tiles") row.push_back(c.bars[m].value_text);
      figures[c.id] = c.bars[m].value;
    }
    table.add(row);
    modules.push_back({{"module", names[m]}, {"colour", module_colour(names[m])},
                       {"tiles", tiles[names[m]]}, {"figures", figures}});
  }
  const nlohmann::json links = links_json(view);
  fmt::print("{}: {} chip(s) of {} x {} tiles, {} slices -> {}\n{}", a.input, map.board.chips,
             map.board.mesh_width, map.board.mesh_height, map.slices.size(), a.output,
             table.str());
  fmt::print("{} links carry {} flits ({} inter-chip), {} to {} flits per link\n",
             links["drawn"].get<int64_t>(), links["loads"].get<std::string>(),
             links["interchip_drawn"].get<int64_t>(), si(links["min_flits"].get<double>()),
             si(links["max_flits"].get<double>()));
  write_json(a.json, {{"input", a.input},
                      {"binary", view.simulation ? view.simulation->binary_path : a.input},
                      {"svg", a.output},
                      {"modules", modules},
                      {"links", links}});
}

}  // namespace

void add_view_command(CLI::App& app) {
  auto args = std::make_shared<ViewArgs>();
  CLI::App* cmd = app.add_subcommand(
      "view", "Draw a binary (or a simulation's JSON) as an SVG: core map, link traffic, modules");
  cmd->add_option("input", args->input,
                  "compiled binary (.ntb), the JSON of `neurotile simulate --json`, or a "
                  "sweep's results (.jsonl)")
      ->required();
  cmd->add_option("-o,--output", args->output, "SVG file to write")->required();
  cmd->add_option("--json", args->json, "also write the per-module figures as JSON to this file");
  cmd->callback([args] { run_view(*args); });
}

}  // namespace tools
