#include "compiler/passes/pipeline.h"

#include <utility>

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
#include "ir/verifier.h"

namespace passes {

namespace {

// A pass that needs nothing but the graph.
template <ir::Graph (*pass)(ir::Graph)>
ir::Graph graph_only(ir::Graph graph, PassContext&) {
  return pass(std::move(graph));
}

ir::Graph fold_batchnorm_noting(ir::Graph graph, PassContext& context) {
  graph = fold_batchnorm(std::move(graph));
  context.notes = unfolded_batchnorms(graph);
  return graph;
}

ir::Graph reassociate_attention_measured(ir::Graph graph, PassContext& context) {
  return reassociate_attention(std::move(graph), context.observations, &context.notes,
                               context.ranges);
}

}  // namespace

const std::vector<Pass>& pipeline_passes() {
  static const std::vector<Pass> passes = {
      {"orthogonalize", graph_only<orthogonalize>},
      {"fold_orthogonal", graph_only<fold_orthogonal>},
      {"fold_batchnorm", fold_batchnorm_noting},
      {"fold_gamma", graph_only<fold_gamma>},
      {"fold_input_norm", graph_only<fold_input_norm>},
      {"fold_scales", graph_only<fold_scales>},
      {"cse", graph_only<cse>},
      {"const_fold", graph_only<const_fold>},
      {"reassociate_attention", reassociate_attention_measured},
      {"dce", graph_only<dce>},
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

ir::Graph run_pass(const Pass& pass, ir::Graph graph, const std::vector<ir::Inputs>& observations,
                   PassReport& report, RealRanges* ranges) {
  report.name = pass.name;
  report.ops_before = static_cast<int64_t>(graph.nodes.size());
  report.params_before = static_cast<double>(graph.parameter_count());
  report.macs_before = dense_macs_per_forward(graph);
  PassContext context{observations, report.notes, ranges};
  graph = pass.run(std::move(graph), context);
  report.ops_after = static_cast<int64_t>(graph.nodes.size());
  report.params_after = static_cast<double>(graph.parameter_count());
  report.macs_after = dense_macs_per_forward(graph);
  return graph;
}

ir::Graph run_pipeline(ir::Graph graph, const std::vector<ir::Inputs>& observations,
                       std::vector<PassReport>* reports) {
  for (const Pass& pass : pipeline_passes()) {
    PassReport report;
    graph = run_pass(pass, std::move(graph), observations, report);
    const std::vector<std::string> problems = ir::verify_all(graph);
    if (!problems.empty())
      throw ir::Error("pass " + std::string(pass.name) + " left an invalid graph: " +
                      problems.front() +
                      (problems.size() > 1
                           ? " (and " + std::to_string(problems.size() - 1) + " more)"
                           : std::string()));
    if (reports) reports->push_back(std::move(report));
  }
  return graph;
}

}  // namespace passes
