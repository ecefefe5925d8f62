// The float pass pipeline (ARCHITECTURE.md, "The pipeline"): training form -> inference form.
// Reading pipeline.cpp tells the whole order; each pass is one file pair in this folder.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "ir/graph.h"

namespace passes {

struct PipelineOptions {
  std::string dump_after;  // a pass name: write the printer's text of the graph after it
  std::string dump_path;   // where that text goes (written atomically)
};

// What one pass did to the graph's size and dense work (MACs of one forward pass: dense MACs
// per execution times executions, summed over the synaptic nodes).
struct PassReport {
  std::string name;
  int64_t ops_before = 0, ops_after = 0;
  double params_before = 0, params_after = 0;
  double macs_before = 0, macs_after = 0;
  std::vector<std::string> notes;  // what the pass left as it was and why (unfolded BNs, ...)
};

using PassFunction = ir::Graph (*)(ir::Graph);

struct Pass {
  const char* name;  // the file name of the pass
  PassFunction run;
};

// The passes in pipeline order.
const std::vector<Pass>& pipeline_passes();

// Runs every pass in order, verifying the graph after each (ir::Error naming the pass and the
// first problem when a pass breaks the IR contract). With options.dump_after set, writes
// ir::print of the graph after that pass to options.dump_path; a name that is no pass, or a
// dump without a path, is an ir::Error listing the pass names. Appends one report per pass to
// `reports` when given.
ir::Graph run_pipeline(ir::Graph graph, const PipelineOptions& options,
                       std::vector<PassReport>* reports);

// Dense MACs of one forward pass of `graph` (what PassReport counts).
double dense_macs_per_forward(const ir::Graph& graph);

}  // namespace passes
