// The checkpoint key options on the command line: inspect --keys (its tables and JSON, with and
// without a model), --rename and a DDP prefix on compile and eval, and --strict alike on every
// command that reads a checkpoint.
#include <gtest/gtest.h>

#include <fstream>

#include "compiler/frontend/checkpoint.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

class CheckpointKeysCli : public cli::SharedDirSuite<CheckpointKeysCli> {
 protected:
  static void SetUpTestSuite() {
    make_dir("checkpoint-keys-cli");
    const auto r = cli::run("init-checkpoint --model tiny --seed 2 -o " + path("tiny.safetensors"));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const frontend::Checkpoint tiny = frontend::read_safetensors(path("tiny.safetensors"));
    metadata_ = tiny.metadata;
    tensors_ = tiny.tensors;
    std::map<std::string, ir::Tensor> ddp, other;
    for (const auto& [key, t] : tensors_) {
      ddp.emplace("module." + key, t);
      other.emplace(key.starts_with("sve.") ? "backbone." + key.substr(4) : key, t);
    }
    frontend::write_safetensors(path("ddp.safetensors"), ddp, metadata_);
    frontend::write_safetensors(path("other.safetensors"), other, metadata_);
    std::ofstream(path("rules.txt")) << "# the vision encoder as the training code names it\n"
                                        "^backbone\\. -> sve.\n";
  }
  // The tiny checkpoint with `change` applied to its tensors.
  template <class Change>
  static std::string variant(const std::string& name, Change change, bool with_config = true) {
    std::map<std::string, ir::Tensor> tensors = tensors_;
    change(tensors);
    const std::string file = path(name + ".safetensors");
    frontend::write_safetensors(file, tensors,
                                with_config ? metadata_ : std::map<std::string, std::string>{});
    return file;
  }
  inline static std::map<std::string, std::string> metadata_;
  inline static std::map<std::string, ir::Tensor> tensors_;
};

const char* const kBias = "sve.downsample1_1.encode_conv.bias";
const char* const kWeight = "sve.downsample1_1.encode_conv.weight";

TEST_F(CheckpointKeysCli, InspectKeysMatchesEveryExpectedKeyOfAMatchingCheckpoint) {
  const auto r = cli::run("inspect " + path("tiny.safetensors") + " --keys --json " +
                          path("keys.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "model tiny: ");
  EXPECT_CONTAINS(r.out, std::string(kWeight) + " ");
  EXPECT_CONTAINS(r.out, "0 renamed, 0 missing, 0 shape mismatches, 0 non-finite; 0 unused");
  const auto facts = json_file(path("keys.json"));
  EXPECT_TRUE(facts["loads"].get<bool>());
  EXPECT_EQ(facts["format"], "safetensors");
  EXPECT_EQ(facts["counts"]["matched"], facts["counts"]["expected"]);
  EXPECT_EQ(facts["keys"].size(), facts["counts"]["expected"].get<size_t>());
  for (const auto& row : facts["keys"]) EXPECT_EQ(row["status"], "matched") << row["key"];
}

TEST_F(CheckpointKeysCli, InspectKeysReportsADdpPrefixAsRenamedFromTheFileKey) {
  const auto r = cli::run("inspect " + path("ddp.safetensors") + " --keys --json " +
                          path("ddp.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "prefix 'module.' stripped from every key");
  EXPECT_CONTAINS(r.out, "file key");
  EXPECT_CONTAINS(r.out, "module." + std::string(kWeight));
  const auto facts = json_file(path("ddp.json"));
  EXPECT_EQ(facts["prefix_stripped"], "module.");
  EXPECT_EQ(facts["counts"]["renamed"], facts["counts"]["expected"]);
  EXPECT_EQ(facts["keys"][0]["file_key"], "module." + facts["keys"][0]["key"].get<std::string>());
}

TEST_F(CheckpointKeysCli, InspectKeysShowsWhatEachRuleRenamed) {
  const auto r = cli::run("inspect " + path("other.safetensors") + " --keys --rename " +
                          path("rules.txt") + " --json " + path("other.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto facts = json_file(path("other.json"));
  ASSERT_EQ(facts["rules"].size(), 1u);
  EXPECT_EQ(facts["rules"][0]["where"], path("rules.txt") + ":2");
  EXPECT_GT(facts["rules"][0]["renamed"].get<int>(), 10);
  EXPECT_EQ(facts["counts"]["missing"], 0);
  EXPECT_EQ(facts["keys"][0]["key"], kWeight);
  EXPECT_EQ(facts["keys"][0]["status"], "renamed");
  EXPECT_EQ(facts["keys"][0]["file_key"], "backbone.downsample1_1.encode_conv.weight");
}

TEST_F(CheckpointKeysCli, InspectKeysListsMissingMismatchedAndUnusedKeysAndFails) {
  const std::string file = variant("broken", [](std::map<std::string, ir::Tensor>& t) {
    t.erase(kWeight);
    t[kBias] = ir::make_tensor({5});
    t["ema.decay"] = ir::make_tensor({1});
  });
  const auto r = cli::run("inspect " + file + " --keys --json " + path("broken.json"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_CONTAINS(r.out, "missing");
  EXPECT_CONTAINS(r.out, "shape mismatch");
  EXPECT_CONTAINS(r.out, "unused key");
  EXPECT_CONTAINS(r.out, "ema.decay");
  EXPECT_CONTAINS(r.out, "closest unused: ema.decay");
  EXPECT_CONTAINS(r.err, "does not load as model tiny: 1 missing, 1 with a wrong shape");
  const auto facts = json_file(path("broken.json"));
  EXPECT_FALSE(facts["loads"].get<bool>());
  EXPECT_EQ(facts["counts"]["missing"], 1);
  EXPECT_EQ(facts["counts"]["shape_mismatch"], 1);
  EXPECT_EQ(facts["counts"]["unused"], 1);
  for (const auto& row : facts["keys"]) {
    if (row["key"] == kWeight) {
      EXPECT_EQ(row["status"], "missing");
      EXPECT_EQ(row["closest_unused"], "ema.decay");
    }
    if (row["key"] == kBias) {
      EXPECT_EQ(row["status"], "shape mismatch");
      EXPECT_EQ(row["found_shape"], nlohmann::json::array({5}));
      EXPECT_EQ(row["expected_shape"], nlohmann::json::array({32}));
    }
  }
  ASSERT_EQ(facts["unused"].size(), 1u);
  EXPECT_EQ(facts["unused"][0]["key"], "ema.decay");
}

TEST_F(CheckpointKeysCli, StrictMakesAnUnusedKeyAnErrorOnEveryCommand) {
  const std::string file = variant("extra", [](std::map<std::string, ir::Tensor>& t) {
    t["ema.decay"] = ir::make_tensor({1});
  });
  EXPECT_EQ(cli::run("inspect " + file + " --keys").exit_code, 0);
  const auto keys = cli::run("inspect " + file + " --keys --strict");
  EXPECT_NE(keys.exit_code, 0);
  EXPECT_CONTAINS(keys.err, "1 unused under --strict");
  for (const std::string& command :
       {"inspect " + file, "eval " + file + " --synthetic", "compile " + file + " -o " +
                                                               path("x.ntb")}) {
    const auto strict = cli::run(command + " --strict");
    EXPECT_NE(strict.exit_code, 0) << command;
    EXPECT_CONTAINS(strict.err, "does not use: 'ema.decay'");
    const auto lenient = cli::run(command);
    EXPECT_EQ(lenient.exit_code, 0) << command << ": " << lenient.err;
    EXPECT_CONTAINS(lenient.err, "tensor 'ema.decay' is not used by the model");
  }
}

TEST_F(CheckpointKeysCli, InspectKeysWithoutAModelListsEveryTensor) {
  const std::string file = variant("bare", [](std::map<std::string, ir::Tensor>&) {}, false);
  const auto r = cli::run("inspect " + file + " --keys --json " + path("bare.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "key");
  EXPECT_CONTAINS(r.out, "dtype");
  EXPECT_EQ(r.out.find("expected key"), std::string::npos);
  const auto facts = json_file(path("bare.json"));
  ASSERT_EQ(facts["tensors"].size(), tensors_.size());
  for (const auto& t : facts["tensors"]) {
    const ir::Tensor& made = tensors_.at(t["key"].get<std::string>());
    EXPECT_EQ(t["shape"], nlohmann::json(made.shape));
    EXPECT_EQ(t["dtype"], ir::dtype_name(made.dtype));
  }
  EXPECT_EQ(facts["skipped"].size(), 0u);
  // A binary is not a checkpoint to list keys of.
  EXPECT_NE(cli::run("inspect x.ntb --keys").exit_code, 0);
}

TEST_F(CheckpointKeysCli, CompileOfARenamedOrDdpCheckpointWritesTheSameBinary) {
  ASSERT_EQ(cli::run("compile " + path("tiny.safetensors") + " --report-count 0 -o " +
                     path("plain.ntb")).exit_code, 0);
  const auto ddp = cli::run("compile " + path("ddp.safetensors") + " --report-count 0 -o " +
                            path("ddp.ntb"));
  ASSERT_EQ(ddp.exit_code, 0) << ddp.err;
  EXPECT_CONTAINS(ddp.err, "the prefix 'module.' is stripped");
  const auto other = cli::run("compile " + path("other.safetensors") + " --rename " +
                              path("rules.txt") + " --report-count 0 -o " + path("other.ntb"));
  ASSERT_EQ(other.exit_code, 0) << other.err;
  const std::string plain = cli::read_file(path("plain.ntb"));
  ASSERT_FALSE(plain.empty());
  EXPECT_EQ(cli::read_file(path("ddp.ntb")), plain);
  EXPECT_EQ(cli::read_file(path("other.ntb")), plain);
}

TEST_F(CheckpointKeysCli, ABadRuleFailsNamingTheFileAndLineWithNoOutput) {
  std::ofstream(path("bad.txt")) << "^backbone\\. -> sve.\n(unclosed -> x\n";
  for (const std::string& command : {"eval " + path("other.safetensors") + " --synthetic",
                                    "inspect " + path("other.safetensors") + " --keys"}) {
    const auto r = cli::run(command + " --rename " + path("bad.txt"));
    EXPECT_NE(r.exit_code, 0) << command;
    EXPECT_CONTAINS(r.err, path("bad.txt") + ":2: bad regular expression '(unclosed'");
    EXPECT_EQ(r.out, "") << command;
  }
}

TEST_F(CheckpointKeysCli, AStateDictKeyIsRefusedForASafetensorsFile) {
  const auto r = cli::run("eval " + path("tiny.safetensors") + " --synthetic --state-dict-key model");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_CONTAINS(r.err, "drop --state-dict-key");
}

}  // namespace
