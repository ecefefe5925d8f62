// Checkpoint + config -> training-form graph, as every command that reads a checkpoint needs it;
// a NIR file (docs/nir.md) -> its lowered graph where a checkpoint is taken.
#pragma once

#include <optional>
#include <ostream>
#include <string>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/nir_lower.h"
#include "ir/graph.h"

namespace frontend {

struct LoadedModel {
  // A checkpoint's model config; for a NIR graph only `name` (the graph's) and `T` are set: it
  // has no VLA layers, observations or paper figures.
  ModelConfig config;
  ir::Graph graph;
  // Set when the graph was lowered from a NIR file: the options it was lowered with.
  std::optional<NirLowerOptions> nir;
};

// How a checkpoint's weights are found and named: --state-dict-key and --allow-global (read),
// --rename (docs/checkpoint-keys.md, "Renaming keys").
struct CheckpointKeyOptions {
  CheckpointOptions read;
  std::string rename;  // a rules file; "" none
};

// Whether `path` is a NIR file: its extension is .nir, or it starts with the HDF5 signature.
bool is_nir_file(const std::string& path);

// Reads `checkpoint_path`; the config is `model` (a name or a path) when given, else the
// checkpoint's "__metadata__"["config"]; neither is an error saying to pass --model. The
// checkpoint is read with `keys.read`, then its keys are mapped to the model's
// (map_to_model_keys: a wrapper prefix stripped, then the `keys.rename` rules); a stripped prefix
// and a rule that renamed no key are a line each on `warnings`. Unused checkpoint keys are an
// error under `strict`, else a warning line each on `warnings`.
// A NIR file (is_nir_file) is read and lowered with `nir` instead; `model` and `keys` must then
// be empty.
LoadedModel load_model(const std::string& checkpoint_path, const std::optional<std::string>& model,
                       bool strict, std::ostream& warnings, const NirLowerOptions& nir = {},
                       const CheckpointKeyOptions& keys = {});

// The model config of a checkpoint as load_model chooses it: `model` when given, else the
// checkpoint's metadata "config" (an ir::Error saying to pass --model when it has none).
ModelConfig checkpoint_model_config(const Checkpoint& checkpoint,
                                    const std::optional<std::string>& model);

}  // namespace frontend
