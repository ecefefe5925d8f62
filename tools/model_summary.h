// Parameters and dense MACs per module of a graph (`neurotile inspect`).
#pragma once

#include <map>
#include <string>

#include "ir/graph.h"

namespace tools {

struct ModuleCost {
  double params = 0;
  double dense_macs = 0;  // per forward pass: dense MACs per execution x executions
};

struct ModelSummary {
  std::map<std::string, ModuleCost> by_module;  // sve, sie, projections, mwsf, state_enc, ...
  ModuleCost total;
};

// Each parameter counts once, for the module of the first node that reads it.
ModelSummary summarize(const ir::Graph& graph);

}  // namespace tools
