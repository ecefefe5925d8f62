#include "compiler/passes/orthogonalize.h"

#include <map>
#include <string>
#include <vector>

#include "compiler/passes/fold_edit.h"
#include "ir/interpreter.h"

namespace passes {

ir::Graph orthogonalize(ir::Graph graph) {
  std::map<std::string, std::vector<int32_t>> users;  // raw key -> nodes applying msign to it
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    ir::Node& node = graph.nodes[i];
    if (node.op != ir::Op::orthogonal || !node.attrs.get_bool("msign")) continue;
    users[node.params.at("matrix")].push_back(static_cast<int32_t>(i));
    node.attrs.set("msign", false);
  }
  std::vector<ParamWrite> writes;
  for (const auto& [key, nodes] : users)
    writes.push_back({nodes, "matrix", key + ".msign", ir::msign(graph.param(key))});
  apply_param_writes(graph, writes, "");
  prune_unused_params(graph);
  return graph;
}

}  // namespace passes
