// The largest magnitude of every real value over the calibration observations, as the float64
// interpreter computes them: what quantize chooses the grids of real values from
// (quantize.h). A compile runs the float model once per calibration observation:
// reassociate_attention's runs record these ranges on their way (reassociate_attention.h) and
// quantize reuses them; quantize measures them itself when it is given no record that covers its
// graph. The record holds for quantize's graph because the passes after reassociate_attention
// change no real value (the attention rewrite sums the same integers, dce removes nodes, and
// orthogonal_as_linear computes the same float64 numbers: docs/ir.md); a pass added after it that
// changes real values must leave the record empty.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "ir/graph.h"
#include "ir/interpreter.h"

namespace passes {

struct RealRanges {
  // max |v| by value name: every real value the runs computed, and the bound real inputs.
  std::map<std::string, double> max_abs;
  int64_t observations = 0;  // the observations measured (0: nothing was)
};

// One float64 run of `graph` on `inputs` (entries the graph has no input for are ignored),
// node by node: `options.precision` is set to f64 and the run keeps what `options` asks for.
// When `ranges` is given, the largest magnitude of each real value is folded into it as the
// value is computed (nothing is kept for it) and its observations counted.
ir::RunResult run_recording_ranges(const ir::Graph& graph, const ir::Inputs& inputs,
                                   ir::RunOptions options, RealRanges* ranges);

// Folds `part` into `into`: the larger magnitude per value, the observations added.
void merge_ranges(RealRanges& into, const RealRanges& part);

// The ranges of `graph`'s real values over `observations`: one run_recording_ranges per
// observation, side by side (side_by_side.h).
RealRanges measure_real_ranges(const ir::Graph& graph, const std::vector<ir::Inputs>& observations);

}  // namespace passes
