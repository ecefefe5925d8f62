// `neurotile inspect CKPT --keys`: every key a model expects and what the checkpoint has for it
// (matched, renamed, missing, shape mismatch), then the file's unused keys and skipped entries;
// without a model, every tensor and skipped entry of the file (docs/checkpoint-keys.md,
// "Checking a checkpoint's keys").
#pragma once

#include <optional>
#include <string>

#include "compiler/frontend/load_model.h"

namespace tools {

// Prints the tables and writes the same facts to `json` (none when empty). With a model
// (`model`, else the checkpoint's metadata config), the keys are mapped as load_model maps them;
// when the checkpoint would not load (a key missing, a wrong shape, a non-finite value, or under
// `strict` an unused key) it ends, after the report, with an ir::Error counting the problems.
void inspect_keys(const std::string& checkpoint_path, const std::optional<std::string>& model,
                  bool strict, const frontend::CheckpointKeyOptions& keys,
                  const std::string& json);

}  // namespace tools
