#include "bench/node_bench.h"

#include "ir/kernels/node_run.h"

namespace bench {

ir::NodeStats run_node_once(const ir::Graph& graph, int32_t index,
                            const std::vector<const ir::Trace*>& inputs, ir::Trace& output) {
  const ir::Node& node = graph.nodes.at(static_cast<size_t>(index));
  bool timed = node.op == ir::Op::lif;
  for (const ir::Trace* in : inputs) timed = timed || in->timing == ir::Timing::timed;
  ir::NodeStats stats;
  output = ir::Trace{};
  output.timing = timed ? ir::Timing::timed : ir::Timing::fixed;
  ir::kernels::NodeRun run{graph, node, ir::Precision::f64, timed, inputs, output, stats, {}};
  stats.executions = run.steps();
  ir::kernels::run_kernel(run);
  return stats;
}

}  // namespace bench
