// `neurotile sweep SPEC.json [--results FILE.jsonl] [--json PATH] [--svg PATH] [--force]`: a
// design-space sweep (docs/design-space.md). Every point of the spec's axes (profile figures,
// chips, weight widths, placers; the grid or a seeded sample) is compiled and its chunk
// simulated, the work no axis changes done once (tools/sweep/point_evaluator.h); each point's
// line is appended to the results file as it finishes, so a rerun of the same spec resumes
// where the last stopped. Then the Pareto front over (latency, hardware energy, chips): a table,
// the same in --json, and an SVG scatter.
//
// The points run through sweep::run_points (tools/sweep/point_runner.h), which an MPI job
// replaces with its own; only this process writes files: in the `done` callback and after.
#include <chrono>
#include <filesystem>
#include <optional>

#include <fmt/core.h>

#include "ir/atomic_file.h"
#include "ir/error.h"
#include "tools/command.h"
#include "tools/report.h"
#include "tools/sweep/point_evaluator.h"
#include "tools/sweep/point_runner.h"
#include "tools/sweep/results_file.h"
#include "tools/sweep/sweep_report.h"
#include "tools/sweep/sweep_spec.h"
#ifdef NEUROTILE_HAVE_MPI
#include "tools/sweep/mpi_runner.h"
#endif

namespace tools {
namespace {

struct SweepArgs {
  std::string spec;
  std::string results;  // default: SPEC's name with .results.jsonl, in the current folder
  std::string json;
  std::string svg;
  bool force = false;
};

std::string default_results(const std::string& spec) {
  return std::filesystem::path(spec).stem().string() + ".results.jsonl";
}

// The points a results file already holds, when it was written for this spec.
std::map<int64_t, std::string> finished_points(const SweepArgs& a, const std::string& results,
                                               const sweep::SweepSpec& spec, int64_t points) {
  if (a.force || !std::filesystem::exists(results)) return {};
  const sweep::ResultsFile old = sweep::read_results(results, INT64_MAX);
  const std::string difference =
      sweep::first_difference(spec.source, old.spec, "in " + a.spec, "in the file");
  if (!difference.empty())
    throw ir::Error(results + " holds the results of another spec (first difference: " +
                    difference + "); give another --results, or --force to discard it and start "
                    "again");
  for (const auto& [index, line] : old.lines)
    if (index >= points)
      throw ir::Error(fmt::format("{} holds the point {}, outside this spec's {} points", results,
                                  index, points));
  return old.lines;
}

// The shared-work counts by their JSON key: the report's `shared_work`, and what a worker rank
// sends rank 0.
constexpr std::pair<const char*, int64_t sweep::SharedWork::*> kSharedWorkFields[] = {
    {"float_graphs", &sweep::SharedWork::float_graphs},
    {"quantizations", &sweep::SharedWork::quantizations},
    {"partitions", &sweep::SharedWork::partitions},
    {"mappings", &sweep::SharedWork::mappings},
    {"functional_runs", &sweep::SharedWork::functional_runs},
    {"chunk_reports", &sweep::SharedWork::chunk_reports},
    {"points", &sweep::SharedWork::points},
    {"failed", &sweep::SharedWork::failed}};

nlohmann::json stats_json(const sweep::SharedWork& s) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [key, field] : kSharedWorkFields) j[key] = s.*field;
  return j;
}

#ifdef NEUROTILE_HAVE_MPI
// The shared work of every worker rank, summed (each sends stats_json of its own).
sweep::SharedWork summed_stats(const std::vector<std::string>& reports) {
  sweep::SharedWork s;
  for (const std::string& report : reports) {
    const nlohmann::json w = nlohmann::json::parse(report);
    for (const auto& [key, field] : kSharedWorkFields) s.*field += w[key].get<int64_t>();
  }
  return s;
}
#endif

void run_sweep(const SweepArgs& a) {
#ifdef NEUROTILE_HAVE_MPI
  // MPI first (docs/sweep-mpi.md): rank 0 reads the results file, hands out the points, writes
  // every file and prints; the other ranks only compute points.
  sweep::MpiJob job;
  const bool writer = job.coordinator();
#else
  const bool writer = true;
#endif
  const auto start = std::chrono::steady_clock::now();
  // The spec is checked whole before anything is written or run.
  const sweep::SweepSpec spec = sweep::load_spec(a.spec);
  const std::vector<sweep::PointCoords> points = sweep::sweep_points(spec);
  const int64_t n = static_cast<int64_t>(points.size());
  const std::string results = a.results.empty() ? default_results(a.spec) : a.results;
  const std::string times = sweep::times_path(results);
  const std::string header = sweep::header_line(spec.source);

  const std::filesystem::path folder = std::filesystem::path(results).parent_path();
  if (writer && !folder.empty() && !std::filesystem::is_directory(folder))
    throw ir::Error("the results file's folder " + folder.string() + " does not exist; create "
                    "it or give another --results");
  std::map<int64_t, std::string> lines;
  std::map<int64_t, std::string> time_lines;
  if (writer) {
    lines = finished_points(a, results, spec, n);
    for (auto& [index, line] : sweep::read_times(times))
      if (lines.count(index)) time_lines[index] = line;
  }
  const int64_t reused = static_cast<int64_t>(lines.size());

  sweep::PointEvaluator evaluator(spec, points);
  std::vector<int64_t> todo;
  for (int64_t i = 0; writer && i < n; ++i)
    if (!lines.count(i)) todo.push_back(i);
  todo = evaluator.sharing_order(std::move(todo));
  const auto run_start = std::chrono::steady_clock::now();
  sweep::SharedWork s;
  {
    // Files are written only in `done` and after run_points: the first finished point rewrites
    // the results file as it stands (a torn last line dropped), then each is appended.
    std::optional<sweep::LineAppender> out, out_times;
    std::optional<ProgressLine> progress;
    if (writer) progress.emplace();
    int64_t finished = 0;
    if (progress) progress->update("sweep points", 0, static_cast<long long>(todo.size()));
    const sweep::RunPoint run_point = [&evaluator](int64_t index) { return evaluator.run(index); };
    const sweep::PointDone done = [&](int64_t index, const std::string& line) {
          if (!out) {
            sweep::write_sorted(results, header, lines);
            sweep::write_sorted(times, "", time_lines);
            out.emplace(results);
            out_times.emplace(times);
          }
          const sweep::SplitLine split = sweep::strip_timings(line);
          out->append(split.result);
          out_times->append(split.times);
          lines[index] = split.result;
          time_lines[index] = split.times;
          progress->update("sweep points", ++finished, static_cast<long long>(todo.size()));
        };
#ifdef NEUROTILE_HAVE_MPI
    const std::vector<std::string> reports = sweep::run_points_mpi(
        job, todo, run_point, done, [&evaluator] { return stats_json(evaluator.stats()).dump(); });
    if (!writer) return;  // a worker rank: rank 0 writes and prints
    s = summed_stats(reports);
#else
    sweep::run_points(todo, run_point, done);
    s = evaluator.stats();
#endif
    progress->done();
  }
  const double run_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - run_start).count();
  sweep::write_sorted(results, header, lines);
  sweep::write_sorted(times, "", time_lines);

  sweep::SweepResults r;
  r.spec = spec.source;
  for (const auto& [index, line] : lines) r.points[index] = nlohmann::json::parse(line);
  std::map<int64_t, nlohmann::json> timing;
  for (const auto& [index, line] : time_lines) timing[index] = nlohmann::json::parse(line);
  const std::vector<sweep::FrontPoint> front = sweep::sweep_front(r);
  nlohmann::json infeasible = nlohmann::json::array();
  for (const auto& [index, line] : r.points)
    if (line.contains("error"))
      infeasible.push_back({{"index", index}, {"values", line["values"]}, {"error", line["error"]}});
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double per_hour = run_s > 0 ? static_cast<double>(todo.size()) * 3600.0 / run_s : 0;

  fmt::print("sweep {}: {} points on the '{}' profile ({} run now, {} already in {}), {} "
             "feasible, {} infeasible\n",
             a.spec, n, spec.base.name, todo.size(), reused, results,
             n - static_cast<int64_t>(infeasible.size()), infeasible.size());
  fmt::print("shared work: {} float graph(s), {} quantization(s), {} partition(s), {} "
             "mapping(s), {} functional run(s), {} chunk report(s); {:.1f} s, {:.0f} points/hour\n",
             s.float_graphs, s.quantizations, s.partitions, s.mappings, s.functional_runs,
             s.chunk_reports, run_s, per_hour);
  // The infeasible points by reason: the first line of each error, the points it holds for.
  std::map<std::string, std::vector<int64_t>> reasons;
  for (const nlohmann::json& f : infeasible) {
    const std::string error = f["error"].get<std::string>();
    reasons[error.substr(0, error.find('\n'))].push_back(f["index"].get<int64_t>());
  }
  for (const auto& [reason, which] : reasons) {
    std::string list;
    for (size_t i = 0; i < which.size() && i < 8; ++i)
      list += (list.empty() ? "" : ", ") + std::to_string(which[i]);
    if (which.size() > 8) list += ", ...";
    fmt::print("  infeasible, {} point(s) ({}): {}\n", which.size(), list, reason);
  }
  fmt::print("\nPareto front over (latency, hardware energy, chips), all minimised: {} point(s)\n"
             "{}",
             front.size(), sweep::front_table(r, front, timing));
  write_json(a.json, {{"spec", a.spec},
                      {"results", results},
                      {"times", times},
                      {"profile", spec.base.name},
                      {"points", n},
                      {"run", todo.size()},
                      {"reused", reused},
                      {"feasible", n - static_cast<int64_t>(infeasible.size())},
                      {"infeasible", infeasible},
                      {"front", sweep::front_json(r, front, timing)},
                      {"shared_work", stats_json(s)},
                      {"run_s", run_s},
                      {"points_per_hour", per_hour},
                      {"seconds", seconds}});
  if (!a.svg.empty())
    ir::write_file_atomically(a.svg, sweep::render_sweep_svg(r, front, sweep::sweep_title(r)));
}

}  // namespace

void add_sweep_command(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep", "Design-space exploration: compile and simulate every point of a spec's axes "
               "(profile figures, chips, weight widths, placers), resumable; the Pareto front "
               "over latency, hardware energy and chips");
  cmd->add_option("spec", args->spec, "the sweep's spec (JSON, docs/design-space.md)")->required();
  cmd->add_option("--results", args->results,
                  "results file (JSON lines), appended point by point and resumed from "
                  "(default: SPEC's name with .results.jsonl, in the current folder)");
  cmd->add_option("--json", args->json, "also write the front and the counts as JSON here");
  cmd->add_option("--svg", args->svg, "also draw latency against hardware energy into this SVG");
  cmd->add_flag("--force", args->force,
                "discard an existing results file (of another spec, or of this one) and start "
                "again");
  cmd->callback([args] { run_sweep(*args); });
}

}  // namespace tools
