#include "ir/interpreter.h"

namespace ir {

Inputs select_inputs(const Graph& graph, Inputs inputs) {
  Inputs selected;
  for (ValueId id : graph.inputs) {
    auto it = inputs.find(graph.value(id).name);
    if (it != inputs.end()) selected.emplace(it->first, std::move(it->second));
  }
  return selected;
}

}  // namespace ir
