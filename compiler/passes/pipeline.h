// The float pass pipeline (docs/architecture.md): training form -> inference form.
// Reading pipeline.cpp tells the whole order; each pass is one file pair in this folder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "compiler/passes/real_ranges.h"
#include "ir/graph.h"
#include "ir/interpreter.h"

namespace passes {

// What one pass did to the graph's size and dense work (MACs of one forward pass: dense MACs
// per execution times executions, summed over the synaptic nodes).
struct PassReport {
  std::string name;
  int64_t ops_before = 0, ops_after = 0;
  double params_before = 0, params_after = 0;
  double macs_before = 0, macs_after = 0;
  std::vector<std::string> notes;  // what the pass left as it was and why (unfolded BNs, ...)
};

// What a pass reads besides the graph, and where it says what it did.
struct PassContext {
  const std::vector<ir::Inputs>& observations;  // calibration observations
  std::vector<std::string>& notes;              // the pass's PassReport::notes
  // Where a pass that runs the float model on the observations records the ranges of its real
  // values for quantize (real_ranges.h), or nullptr.
  RealRanges* ranges = nullptr;
};

using PassFunction = ir::Graph (*)(ir::Graph, PassContext&);

struct Pass {
  const char* name;  // the file name of the pass
  PassFunction run;
};

// The passes in pipeline order.
const std::vector<Pass>& pipeline_passes();

// Runs `pass` on `graph` with the calibration `observations` (graph inputs by name) and fills
// `report` (sizes and dense work before and after, the pass's notes). Does not verify. `ranges`
// (PassContext::ranges) is where a measuring pass records the real values' ranges.
ir::Graph run_pass(const Pass& pass, ir::Graph graph, const std::vector<ir::Inputs>& observations,
                   PassReport& report, RealRanges* ranges = nullptr);

// Runs every pass in order on `observations` (the calibration observations the measuring passes
// run on: reassociate_attention's event counts), verifying the graph after each (ir::Error
// naming the pass and the first problem when a pass breaks the IR contract). Appends one report
// per pass to `reports` when given. The compile driver (compiler/driver/driver.h) runs the same
// passes one stage at a time, with dumps between them.
ir::Graph run_pipeline(ir::Graph graph, const std::vector<ir::Inputs>& observations,
                       std::vector<PassReport>* reports);

// Dense MACs of one forward pass of `graph` (what PassReport counts).
double dense_macs_per_forward(const ir::Graph& graph);

}  // namespace passes
