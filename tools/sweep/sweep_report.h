// What a sweep's results say (docs/design-space.md, "Pareto"): the feasible points' Pareto front
// over (latency per chunk, hardware energy, chips), all minimised, as a table, as JSON and as an
// SVG scatter of latency against hardware energy, chips as colour, the front drawn. `sweep`
// prints it after its points; `view RESULTS.jsonl` draws it from a results file.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tools/sweep/pareto.h"

namespace sweep {

struct SweepResults {
  nlohmann::json spec;                      // the results file's header
  std::map<int64_t, nlohmann::json> points;  // every point's line, by index
};

// The results file at `path` (results_file.h), its lines parsed.
SweepResults load_sweep_results(const std::string& path);

// The front of the feasible points (those without "error").
std::vector<FrontPoint> sweep_front(const SweepResults& results);

// The front as a table: index, each axis's value, chips, tiles, latency, both energies,
// packet-hops, peak link flits, and the seconds of `times` (index -> {"compile_s", ...}) when
// it holds the point.
std::string front_table(const SweepResults& results, const std::vector<FrontPoint>& front,
                        const std::map<int64_t, nlohmann::json>& times);

// The front's points as JSON (their lines, with "equals" and the seconds when known).
nlohmann::json front_json(const SweepResults& results, const std::vector<FrontPoint>& front,
                          const std::map<int64_t, nlohmann::json>& times);

// The chart's title: "CHECKPOINT on PROFILE: N points" from the spec in the file's header.
std::string sweep_title(const SweepResults& results);

// The scatter, one circle per feasible point (a tooltip each, data-index), the front's points
// ringed and joined in latency order. The same results give the same bytes.
std::string render_sweep_svg(const SweepResults& results, const std::vector<FrontPoint>& front,
                             const std::string& title);

}  // namespace sweep
