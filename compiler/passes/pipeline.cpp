#include "compiler/passes/pipeline.h"

#include "compiler/passes/const_fold.h"
#include "compiler/passes/cse.h"
#include "compiler/passes/dce.h"
#include "compiler/passes/fold_batchnorm.h"
#include "compiler/passes/fold_gamma.h"
#include "compiler/passes/fold_input_norm.h"
#include "compiler/passes/fold_orthogonal.h"
#include "compiler/passes/fold_scales.h"
#include "compiler/passes/orthogonalize.h"
#include "compiler/passes/reassociate_attention.h"
#include "ir/cost.h"
#include "ir/error.h"
#include "ir/printer.h"
#include "ir/verifier.h"
#include "runtime/atomic_file.h"

namespace passes {

const std::vector<Pass>& pipeline_passes() {
  static const std::vector<Pass> passes = {
      {"orthogonalize", orthogonalize},
      {"fold_orthogonal", fold_orthogonal},
      {"fold_batchnorm", fold_batchnorm},
      {"fold_gamma", fold_gamma},
      {"fold_input_norm", fold_input_norm},
      {"fold_scales", fold_scales},
      {"cse", cse},
      {"const_fold", const_fold},
      {"reassociate_attention", reassociate_attention},
      {"dce", dce},
  };
  return passes;
}

double dense_macs_per_forward(const ir::Graph& graph) {
  double macs = 0;
  for (const ir::Node& node : graph.nodes)
    if (ir::is_synaptic(node.op))
      macs += ir::dense_macs_per_execution(graph, node) *
              static_cast<double>(ir::executions(graph, node));
  return macs;
}

namespace {

std::string pass_names() {
  std::string names;
  for (const Pass& p : pipeline_passes()) names += (names.empty() ? "" : ", ") + std::string(p.name);
  return names;
}

}  // namespace

ir::Graph run_pipeline(ir::Graph graph, const PipelineOptions& options,
                       std::vector<PassReport>* reports) {
  if (!options.dump_after.empty()) {
    bool known = false;
    for (const Pass& p : pipeline_passes()) known = known || options.dump_after == p.name;
    if (!known)
      throw ir::Error("--dump-ir names the pass '" + options.dump_after +
                      "', which the pipeline does not have; use one of: " + pass_names());
    if (options.dump_path.empty())
      throw ir::Error("dumping the IR after '" + options.dump_after +
                      "' needs a file to write it to; give a dump path");
  }
  for (const Pass& pass : pipeline_passes()) {
    PassReport report;
    report.name = pass.name;
    report.ops_before = static_cast<int64_t>(graph.nodes.size());
    report.params_before = static_cast<double>(graph.parameter_count());
    report.macs_before = dense_macs_per_forward(graph);
    graph = pass.run(std::move(graph));
    const std::vector<std::string> problems = ir::verify_all(graph);
    if (!problems.empty())
      throw ir::Error("pass " + std::string(pass.name) + " left an invalid graph: " +
                      problems.front() +
                      (problems.size() > 1
                           ? " (and " + std::to_string(problems.size() - 1) + " more)"
                           : std::string()));
    report.ops_after = static_cast<int64_t>(graph.nodes.size());
    report.params_after = static_cast<double>(graph.parameter_count());
    report.macs_after = dense_macs_per_forward(graph);
    if (report.name == "fold_batchnorm") report.notes = unfolded_batchnorms(graph);
    if (options.dump_after == pass.name)
      runtime::write_file_atomically(options.dump_path, ir::print(graph));
    if (reports) reports->push_back(std::move(report));
  }
  return graph;
}

}  // namespace passes
