#include "tools/model_summary.h"

#include <set>

#include "ir/cost.h"

namespace tools {

ModelSummary summarize(const ir::Graph& graph) {
  ModelSummary s;
  std::set<std::string> counted;
  for (const ir::Node& node : graph.nodes) {
    if (node.op == ir::Op::input) continue;
    ModuleCost& m = s.by_module[node.module];
    for (const auto& [role, key] : node.params) {
      if (key.starts_with("const.") || !counted.insert(key).second) continue;
      m.params += static_cast<double>(graph.param(key).numel());
    }
    m.dense_macs += ir::dense_macs_per_execution(graph, node) *
                    static_cast<double>(ir::executions(graph, node));
  }
  for (const auto& [name, m] : s.by_module) {
    s.total.params += m.params;
    s.total.dense_macs += m.dense_macs;
  }
  return s;
}

}  // namespace tools
