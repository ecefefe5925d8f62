#include "compiler/frontend/load_model.h"

#include <array>
#include <fstream>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/key_map.h"
#include "compiler/frontend/model_keys.h"
#include "compiler/frontend/nir_file.h"
#include "compiler/frontend/param_source.h"
#include "compiler/frontend/vla_builder.h"
#include "ir/error.h"

namespace frontend {
namespace {

LoadedModel load_nir(const std::string& path, const std::optional<std::string>& model,
                     const NirLowerOptions& options, const CheckpointKeyOptions& keys) {
  if (model)
    throw ir::Error("--model " + *model + " applies to checkpoints; the NIR file '" + path +
                    "' carries its own graph: drop --model");
  const auto refuse = [&](const std::string& option) {
    throw ir::Error(option + " applies to checkpoints; the NIR file '" + path +
                    "' names its parameters itself: drop " + option);
  };
  if (keys.read.state_dict_key) refuse("--state-dict-key");
  if (!keys.read.inert_globals.empty()) refuse("--allow-global");
  if (!keys.rename.empty()) refuse("--rename");
  LoadedModel m;
  m.graph = lower_nir(nir::read_nir(path), options);
  m.config.name = m.graph.model;
  m.config.T = m.graph.timesteps;
  m.nir = options;
  return m;
}

}  // namespace

bool is_nir_file(const std::string& path) {
  if (path.size() > 4 && path.compare(path.size() - 4, 4, ".nir") == 0) return true;
  // The HDF5 superblock signature at offset 0 (a NIR file written with another extension).
  static constexpr std::array<char, 8> kHdf5{'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream in(path, std::ios::binary);
  std::array<char, 8> head{};
  return in.read(head.data(), head.size()) && head == kHdf5;
}

ModelConfig checkpoint_model_config(const Checkpoint& checkpoint,
                                    const std::optional<std::string>& model) {
  if (model) return load_model_config(*model);
  auto it = checkpoint.metadata.find("config");
  if (it == checkpoint.metadata.end())
    throw ir::Error("checkpoint '" + checkpoint.path +
                    "' carries no model config in its metadata: pass --model (e.g. --model "
                    "libero or --model path/to/config.json)");
  return parse_model_config(it->second, "in the metadata of '" + checkpoint.path + "'");
}

LoadedModel load_model(const std::string& checkpoint_path, const std::optional<std::string>& model,
                       bool strict, std::ostream& warnings, const NirLowerOptions& nir,
                       const CheckpointKeyOptions& keys) {
  if (is_nir_file(checkpoint_path)) return load_nir(checkpoint_path, model, nir, keys);
  const RenameRules rules = keys.rename.empty() ? RenameRules{} : read_rename_rules(keys.rename);
  Checkpoint checkpoint = read_checkpoint(checkpoint_path, keys.read);
  ModelConfig config = checkpoint_model_config(checkpoint, model);
  const KeyMapReport mapping = map_to_model_keys(checkpoint, config, rules);
  if (!mapping.prefix.empty())
    warnings << "note: checkpoint '" << checkpoint_path << "': the prefix '" << mapping.prefix
             << "' is stripped from every key (the model's keys have none)\n";
  for (size_t i = 0; i < rules.rules.size(); ++i)
    if (mapping.rule_matches[i] == 0)
      warnings << "warning: rename rule " << rules.rules[i].where << " ('"
               << rules.rules[i].pattern << "') renamed no key of '" << checkpoint_path << "'\n";
  CheckpointParams params(checkpoint);
  ir::Graph graph = build_model(config, params);
  params.reader().finish(strict, warnings);
  return {std::move(config), std::move(graph), std::nullopt};
}

}  // namespace frontend
