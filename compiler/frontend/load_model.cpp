#include "compiler/frontend/load_model.h"

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/param_source.h"
#include "compiler/frontend/vla_builder.h"
#include "ir/error.h"

namespace frontend {

LoadedModel load_model(const std::string& checkpoint_path, const std::optional<std::string>& model,
                       bool strict, std::ostream& warnings) {
  const Checkpoint checkpoint = read_checkpoint(checkpoint_path);
  ModelConfig config;
  if (model) {
    config = load_model_config(*model);
  } else {
    auto it = checkpoint.metadata.find("config");
    if (it == checkpoint.metadata.end())
      throw ir::Error("checkpoint '" + checkpoint_path +
                      "' carries no model config in its metadata: pass --model (e.g. --model "
                      "libero or --model path/to/config.json)");
    config = parse_model_config(it->second, "in the metadata of '" + checkpoint_path + "'");
  }
  CheckpointParams params(checkpoint);
  ir::Graph graph = build_model(config, params);
  params.reader().finish(strict, warnings);
  return {std::move(config), std::move(graph)};
}

}  // namespace frontend
