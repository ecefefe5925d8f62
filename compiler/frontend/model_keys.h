// The keys a model takes from a checkpoint, and the checkpoint's keys mapped to them: prefix
// detection, then the --rename rules (docs/checkpoint-keys.md, "Renaming keys").
#pragma once

#include <string>
#include <vector>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/key_map.h"
#include "compiler/frontend/model_config.h"
#include "ir/tensor.h"

namespace frontend {

struct ExpectedKey {
  std::string key;
  ir::Shape shape;
};

// Every key build_model takes for `config`, in the order it takes them, with the shape it
// requires. The builder is run on zero weights; `checkpoint` answers only its questions of
// which keys exist (the SIE form: docs/checkpoint-keys.md), so the list is the one this
// checkpoint is checked against.
std::vector<ExpectedKey> expected_keys(const ModelConfig& config, const Checkpoint& checkpoint);

// Maps `checkpoint`'s keys to `config`'s: when its keys share a wrapper prefix
// (strippable_prefixes), the prefix stripped is the one after which (and after `rules`) the most
// expected keys are found, the shortest on a tie, "" when none finds more than no stripping;
// then `rules` are applied (map_keys).
KeyMapReport map_to_model_keys(Checkpoint& checkpoint, const ModelConfig& config,
                               const RenameRules& rules);

}  // namespace frontend
