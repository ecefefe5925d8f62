// load_model maps a checkpoint's keys to the model's: a DDP / torch.compile prefix is stripped
// when that makes them match, --rename rules rename them, and --strict refuses unused keys.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/load_model.h"
#include "compiler/frontend/model_keys.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "ir/printer.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

using testing_helpers::message_of;

const frontend::SyntheticCheckpoint& tiny() {
  static const frontend::SyntheticCheckpoint c = frontend::make_synthetic_checkpoint(
      frontend::load_model_config("tiny"), 3, 1, frontend::SieForm::training);
  return c;
}

class LoadModelKeys : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing_paths::temp_dir("load-model-keys"); }

  // The tiny checkpoint with every key k renamed to rename(k), written as safetensors.
  template <class Rename>
  std::string write(const std::string& name, Rename rename,
                    const std::map<std::string, ir::Tensor>& extra = {}) {
    std::map<std::string, ir::Tensor> tensors;
    for (const auto& [key, t] : tiny().tensors) tensors.emplace(rename(key), t);
    for (const auto& [key, t] : extra) tensors.emplace(key, t);
    const std::string path = dir_ + "/" + name + ".safetensors";
    frontend::write_safetensors(path, tensors, tiny().metadata);
    return path;
  }
  std::string rules(const std::string& text) {
    const std::string path = dir_ + "/rules.txt";
    std::ofstream(path) << text;
    return path;
  }
  std::string graph_text(const std::string& path, const frontend::CheckpointKeyOptions& keys = {},
                         bool strict = false) {
    std::ostringstream warnings;
    const std::string text =
        ir::print(frontend::load_model(path, std::nullopt, strict, warnings, {}, keys).graph);
    warnings_ = warnings.str();
    return text;
  }

  std::string dir_, warnings_;
};

std::string same(const std::string& k) { return k; }

TEST_F(LoadModelKeys, ADdpPrefixIsStrippedAndGivesTheSameGraph) {
  const std::string plain = graph_text(write("plain", same));
  EXPECT_EQ(warnings_, "");
  const std::string ddp = graph_text(write("ddp", [](const std::string& k) { return "module." + k; }));
  EXPECT_EQ(ddp, plain);
  EXPECT_CONTAINS(warnings_, "the prefix 'module.' is stripped from every key");
}

TEST_F(LoadModelKeys, ARepeatedPrefixIsStrippedWhole) {
  const std::string plain = graph_text(write("plain", same));
  EXPECT_EQ(graph_text(write("wrapped", [](const std::string& k) { return "module._orig_mod." + k; })),
            plain);
  EXPECT_CONTAINS(warnings_, "the prefix 'module._orig_mod.'");
}

TEST_F(LoadModelKeys, OnATieNoPrefixIsStrippedSoTheRulesSeeTheFileKeys) {
  frontend::Checkpoint c = frontend::in_memory_checkpoint("c", {});
  for (const auto& [key, t] : tiny().tensors) c.tensors.emplace("model." + key, t);
  // The rule alone, and stripping "model." then the rule, both find every expected key.
  const auto rules = frontend::parse_rename_rules("^model\\.(.*) -> $1\n", "r.txt");
  const auto report =
      frontend::map_to_model_keys(c, frontend::load_model_config("tiny"), rules);
  EXPECT_EQ(report.prefix, "");
  EXPECT_EQ(report.rule_matches[0], static_cast<int64_t>(tiny().tensors.size()));
  EXPECT_TRUE(c.tensors.count("sve.downsample1_1.encode_conv.weight"));
}

TEST_F(LoadModelKeys, RenameRulesMapAnotherNamingAndGiveTheSameGraph) {
  const std::string plain = graph_text(write("plain", same));
  const std::string path = write("other", [](const std::string& k) {
    return k.starts_with("sve.") ? "backbone." + k.substr(4) : k;
  });
  frontend::CheckpointKeyOptions keys;
  keys.rename = rules("# the vision encoder under its training-code name\n^backbone\\. -> sve.\n"
                      "^never\\. -> x.\n");
  EXPECT_EQ(graph_text(path, keys), plain);
  EXPECT_CONTAINS(warnings_, "rename rule " + dir_ + "/rules.txt:3 ('^never\\.') renamed no key");
  // Without the rules the builder names the first key it misses and points at --rename.
  EXPECT_CONTAINS(message_of([&] { graph_text(path); }), "--rename");
}

TEST_F(LoadModelKeys, ARenamedKeyOfTheWrongShapeNamesItsFileKey) {
  const std::string path = dir_ + "/other.safetensors";
  std::map<std::string, ir::Tensor> tensors;
  for (const auto& [key, t] : tiny().tensors)
    tensors.emplace(key.starts_with("sve.") ? "backbone." + key.substr(4) : key,
                    key == "sve.downsample1_1.encode_conv.bias" ? ir::make_tensor({3}) : t);
  frontend::write_safetensors(path, tensors, tiny().metadata);
  frontend::CheckpointKeyOptions keys;
  keys.rename = rules("^backbone\\. -> sve.\n");
  EXPECT_CONTAINS(message_of([&] { graph_text(path, keys); }),
                  "tensor 'sve.downsample1_1.encode_conv.bias' (the file's "
                  "'backbone.downsample1_1.encode_conv.bias')");
}

TEST_F(LoadModelKeys, ABadRuleIsRefusedBeforeTheCheckpointIsRead) {
  frontend::CheckpointKeyOptions keys;
  keys.rename = rules("^ok -> fine\n[unclosed -> x\n");
  const std::string m = message_of([&] { graph_text(dir_ + "/does-not-exist.safetensors", keys); });
  EXPECT_CONTAINS(m, dir_ + "/rules.txt:2");
  EXPECT_CONTAINS(m, "bad regular expression '[unclosed'");
}

TEST_F(LoadModelKeys, TwoKeysRenamedToOneNameAreRefusedNamingBoth) {
  const std::string path = write("plain", same, {{"backbone.head.w", ir::make_tensor({1})},
                                                 {"extra.head.w", ir::make_tensor({1})}});
  frontend::CheckpointKeyOptions keys;
  keys.rename = rules("^(backbone|extra)\\. -> x.\n");
  const std::string m = message_of([&] { graph_text(path, keys); });
  EXPECT_CONTAINS(m, "'backbone.head.w' by the rule");
  EXPECT_CONTAINS(m, "'extra.head.w' by the rule");
  EXPECT_CONTAINS(m, "both renamed to 'x.head.w'");
}

TEST_F(LoadModelKeys, StrictRefusesAnUnusedKeyAfterMappingAndOtherwiseWarns) {
  const std::string path = write("ddp", [](const std::string& k) { return "module." + k; },
                                 {{"module.ema.decay", ir::make_tensor({1})}});
  EXPECT_CONTAINS(message_of([&] { graph_text(path, {}, true); }),
                  "1 tensor the model does not use: 'ema.decay'");
  graph_text(path, {}, false);
  EXPECT_CONTAINS(warnings_, "tensor 'ema.decay' is not used by the model");
}

TEST_F(LoadModelKeys, ExpectedKeysAreEveryKeyOfTheSyntheticCheckpoint) {
  const auto c = frontend::in_memory_checkpoint("c", tiny().tensors);
  const auto expected = frontend::expected_keys(frontend::load_model_config("tiny"), c);
  std::map<std::string, ir::Shape> listed;
  for (const auto& e : expected) listed.emplace(e.key, e.shape);
  std::map<std::string, ir::Shape> made;
  for (const auto& [key, t] : tiny().tensors)
    if (!key.ends_with("num_batches_tracked")) made.emplace(key, t.shape);
  EXPECT_EQ(listed, made);
}

TEST_F(LoadModelKeys, KeyOptionsAreRefusedForANirFile) {
  frontend::CheckpointKeyOptions keys;
  keys.rename = rules("a -> b\n");
  const std::string nir = dir_ + "/net.nir";
  std::ofstream(nir) << "x";
  EXPECT_CONTAINS(message_of([&] { graph_text(nir, keys); }), "drop --rename");
}

}  // namespace
