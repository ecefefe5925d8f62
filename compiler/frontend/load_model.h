// Checkpoint + config -> training-form graph, as every command that reads a checkpoint needs it.
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "compiler/frontend/model_config.h"
#include "ir/graph.h"

namespace frontend {

struct LoadedModel {
  ModelConfig config;
  ir::Graph graph;
};

// Reads `checkpoint_path`; the config is `model` (a name or a path) when given, else the
// checkpoint's "__metadata__"["config"]; neither is an error saying to pass --model. Unused
// checkpoint keys are an error under `strict`, else a warning line each on `warnings`.
LoadedModel load_model(const std::string& checkpoint_path, const std::optional<std::string>& model,
                       bool strict, std::ostream& warnings);

}  // namespace frontend
