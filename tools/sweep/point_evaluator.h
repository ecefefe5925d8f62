// One point of a sweep: its profile and options compiled and its chunk simulated, with the work
// that does not depend on an axis done once and reused (docs/design-space.md, "What points
// share"). The stages a point needs, from the float graph to the simulated chunk, are each
// cached under the axis values they read:
//
//   float graph     frontend and the float passes        once per sweep
//   fixed graph     quantize, and the traffic profile    per weight width (and membrane_bits)
//   partition       the tile slices                      per figure the partition reads, chips
//   mapping         place, route, codegen, functional    per placer and figure the design rules
//                   execution                            or the binary read
//   chunk           timing and energy (report_chunk)     every point
//
// A figure only the timing or energy models read (FigureLevel::simulate) re-prices the mapping's
// functional execution, as `sensitivity` does; the binary such a point would compile to differs
// from the shared one in its profile alone. Each cache keeps the latest entry: run the points in
// sharing_order and each distinct entry is made once.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tools/sweep/figure_level.h"
#include "tools/sweep/sweep_spec.h"

namespace sweep {

// How often each shared stage ran, failed runs included (the sweep's JSON "shared_work").
struct SharedWork {
  int64_t float_graphs = 0;     // frontend + float passes
  int64_t quantizations = 0;    // quantize + traffic profile
  int64_t partitions = 0;
  int64_t mappings = 0;         // place + route + codegen
  int64_t functional_runs = 0;  // the simulator's functional execution
  int64_t chunk_reports = 0;    // timing + energy: one per point simulated
  int64_t points = 0;           // run() calls
  int64_t failed = 0;           // points whose line holds an error
};

// The timing fields of a point's line: run() puts them in, the results file leaves them out
// (strip_timings) and the side file keeps them.
inline constexpr const char* kTimingKeys[] = {"compile_s", "simulate_s"};

class PointEvaluator {
 public:
  PointEvaluator(const SweepSpec& spec, std::vector<PointCoords> points);
  ~PointEvaluator();
  PointEvaluator(const PointEvaluator&) = delete;
  PointEvaluator& operator=(const PointEvaluator&) = delete;

  // Point `index`'s line: {"index", "values", and "chips", "tiles", "latency_cycles",
  // "latency_us", "breakdown_cycles", "paper_mj", "hardware_mj", "hardware_terms_mj",
  // "packet_hops", "peak_link_flits" — or "error", the ir::Error of its compile or simulation},
  // with its timings (kTimingKeys). Throws only for what stops the whole sweep (an unreadable
  // checkpoint: the float graph).
  std::string run(int64_t index);

  // `todo` reordered so that points sharing a stage follow each other (by weight width, then
  // partition, then mapping, then index).
  std::vector<int64_t> sharing_order(std::vector<int64_t> todo) const;

  const SharedWork& stats() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

// `line` without its timing fields, and those as {"index", ...} (the side file's line).
struct SplitLine {
  std::string result;
  std::string times;
};
SplitLine strip_timings(const std::string& line);

}  // namespace sweep
