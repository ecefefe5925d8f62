// PyTorch checkpoints on the command line, end to end: inspect --keys of a .pt without a model,
// Lightning's `model.` and DDP's `module.` prefixes compiled to the safetensors binary,
// --state-dict-key, --allow-global on a training checkpoint, --strict, and hostile files refused
// with no output. The .pt files come from tests/compiler/frontend/pt/write_pt_files.py (the
// fixture pt_files, and its --convert of the tiny checkpoint).
#include <gtest/gtest.h>

#include <filesystem>

#include "compiler/frontend/checkpoint.h"
#include "tests/compiler/frontend/pt/pt_files.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

class PtKeysCli : public cli::SharedDirSuite<PtKeysCli> {
 protected:
  // The tiny checkpoint as safetensors, its plain binary, and the same tensors as .pt files in
  // write_pt_files.py's layouts.
  static void SetUpTestSuite() {
    make_dir("pt-keys-cli");
    if (!pt_testing::pt_files_dir()) return;  // every test skips, naming python3-torch
    const auto init = cli::run("init-checkpoint --model tiny --seed 2 -o " + path("tiny.safetensors"));
    if (init.exit_code != 0) {
      setup_error_ = "init-checkpoint failed: " + init.err;
      return;
    }
    if (pt_testing::convert_to_pt_layouts(path("tiny.safetensors"), dir_) != 0) {
      setup_error_ = "--convert-layouts failed: " + cli::read_file(path("convert.log"));
      return;
    }
    const auto plain = cli::run("compile " + path("tiny.safetensors") + " --report-count 0 -o " +
                                path("plain.ntb"));
    if (plain.exit_code != 0) setup_error_ = "the plain compile failed: " + plain.err;
  }

  void SetUp() override {
    const auto files = pt_testing::pt_files_dir();
    if (!files) GTEST_SKIP() << pt_testing::why_missing();
    pt_files_ = *files;
    ASSERT_EQ(setup_error_, "");
  }

  // Compiles `args` (a checkpoint and options) for the tiny model to `name`.ntb.
  static cli::Result compile(const std::string& args, const std::string& name) {
    return cli::run("compile " + args + " --model tiny --report-count 0 -o " + path(name + ".ntb"));
  }
  static std::string plain_binary() { return cli::read_file(path("plain.ntb")); }

  inline static std::string setup_error_;
  std::string pt_files_;
};

TEST_F(PtKeysCli, InspectKeysOfAPtWithoutAModelListsEveryTensorAndEverySkippedEntry) {
  const std::string file = pt_files_ + "/dtypes.pt";
  const frontend::Checkpoint read = frontend::read_checkpoint(file);
  ASSERT_FALSE(read.skipped.empty());
  const auto r = cli::run("inspect " + file + " --keys --json " + path("dtypes.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_CONTAINS(r.out, "(pt): " + std::to_string(read.tensors.size()) + " tensors, " +
                             std::to_string(read.skipped.size()) + " skipped entries");
  EXPECT_EQ(r.out.find("expected key"), std::string::npos);
  for (const auto& [key, t] : read.tensors) EXPECT_CONTAINS(r.out, key);
  EXPECT_CONTAINS(r.out, "skipped entry");
  for (const frontend::SkippedEntry& s : read.skipped) EXPECT_CONTAINS(r.out, s.what);
  const auto facts = json_file(path("dtypes.json"));
  EXPECT_EQ(facts["format"], "pt");
  ASSERT_EQ(facts["tensors"].size(), read.tensors.size());
  for (const auto& t : facts["tensors"]) {
    const ir::Tensor& want = read.tensors.at(t["key"].get<std::string>());
    EXPECT_EQ(t["dtype"], ir::dtype_name(want.dtype)) << t["key"];
    EXPECT_EQ(t["shape"], nlohmann::json(want.shape)) << t["key"];
  }
  ASSERT_EQ(facts["skipped"].size(), read.skipped.size());
  for (size_t i = 0; i < read.skipped.size(); ++i) {
    EXPECT_EQ(facts["skipped"][i]["key"], read.skipped[i].key);
    EXPECT_EQ(facts["skipped"][i]["what"], read.skipped[i].what);
  }
  // The unread dtypes are among the skipped entries, with their dtype named.
  EXPECT_CONTAINS(facts["skipped"].dump(), "\"complex64\"");
  EXPECT_CONTAINS(facts["skipped"].dump(), "\"bool\"");
}

TEST_F(PtKeysCli, ALightningModelPrefixCkptAndADdpPtCompileToTheSafetensorsBinary) {
  const auto lightning = compile(path("model_prefix.ckpt"), "model_prefix");
  ASSERT_EQ(lightning.exit_code, 0) << lightning.err;
  EXPECT_CONTAINS(lightning.err, "the prefix 'model.' is stripped");
  const auto ddp = compile(path("ddp.pt"), "ddp");
  ASSERT_EQ(ddp.exit_code, 0) << ddp.err;
  EXPECT_CONTAINS(ddp.err, "the prefix 'module.' is stripped");
  ASSERT_FALSE(plain_binary().empty());
  EXPECT_EQ(cli::read_file(path("model_prefix.ntb")), plain_binary());
  EXPECT_EQ(cli::read_file(path("ddp.ntb")), plain_binary());
}

TEST_F(PtKeysCli, InspectKeysOfADdpPtReportsEveryKeyRenamedFromItsModulePrefixedFileKey) {
  const auto r = cli::run("inspect " + path("ddp.pt") + " --model tiny --keys --json " +
                          path("ddp.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto facts = json_file(path("ddp.json"));
  EXPECT_EQ(facts["format"], "pt");
  EXPECT_EQ(facts["prefix_stripped"], "module.");
  EXPECT_EQ(facts["counts"]["renamed"], facts["counts"]["expected"]);
  for (const auto& row : facts["keys"])
    EXPECT_EQ(row["file_key"], "module." + row["key"].get<std::string>());
}

TEST_F(PtKeysCli, StateDictKeyPicksANestedDictAndAWrongOneListsTheDictsHoldingTensors) {
  const auto undetected = compile(path("nested.pt"), "undetected");
  EXPECT_NE(undetected.exit_code, 0);
  EXPECT_CONTAINS(undetected.err, "the dicts that hold tensors: 'run.weights', 'teacher'");
  EXPECT_CONTAINS(undetected.err, "--state-dict-key");
  EXPECT_FALSE(std::filesystem::exists(path("undetected.ntb")));

  const auto picked = compile(path("nested.pt") + " --state-dict-key run.weights", "picked");
  ASSERT_EQ(picked.exit_code, 0) << picked.err;
  EXPECT_EQ(cli::read_file(path("picked.ntb")), plain_binary());

  for (const std::string key : {"run.weight", "run.step", "teacher.w"}) {
    const auto wrong = compile(path("nested.pt") + " --state-dict-key " + key, "wrong");
    EXPECT_NE(wrong.exit_code, 0) << key;
    EXPECT_CONTAINS(wrong.err, "--state-dict-key '" + key + "'");
    EXPECT_CONTAINS(wrong.err, "the dicts that hold tensors: 'run.weights', 'teacher'");
    EXPECT_FALSE(std::filesystem::exists(path("wrong.ntb"))) << key;
  }
}

TEST_F(PtKeysCli, ATrainingCheckpointWithAnArgparseNamespaceNeedsAllowGlobalThenListsItSkipped) {
  const auto refused = cli::run("inspect " + path("training.pt") + " --keys");
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_CONTAINS(refused.err, "GLOBAL 'argparse.Namespace' while building 'args'");
  EXPECT_CONTAINS(refused.err, "pass --allow-global argparse.Namespace");
  EXPECT_CONTAINS(refused.err, "torch.save(model.state_dict(), path)");
  EXPECT_EQ(refused.out, "");
  const auto refused_compile = compile(path("training.pt"), "refused");
  EXPECT_NE(refused_compile.exit_code, 0);
  EXPECT_FALSE(std::filesystem::exists(path("refused.ntb")));

  const auto listed = cli::run("inspect " + path("training.pt") +
                               " --keys --allow-global argparse.Namespace --json " +
                               path("training.json"));
  ASSERT_EQ(listed.exit_code, 0) << listed.err;
  EXPECT_CONTAINS(listed.out, "argparse.Namespace record (inert, never called)");
  const auto facts = json_file(path("training.json"));
  EXPECT_EQ(facts["state_dict_key"], "model");
  std::map<std::string, std::string> skipped;
  for (const auto& s : facts["skipped"]) skipped[s["key"]] = s["what"];
  EXPECT_EQ(skipped["args"], "argparse.Namespace record (inert, never called)");
  EXPECT_CONTAINS(skipped["epoch"], "7");
  EXPECT_CONTAINS(skipped["optimizer"], "dict");

  const auto compiled = compile(path("training.pt") + " --allow-global argparse.Namespace",
                                "training");
  ASSERT_EQ(compiled.exit_code, 0) << compiled.err;
  EXPECT_EQ(cli::read_file(path("training.ntb")), plain_binary());
}

TEST_F(PtKeysCli, StrictMakesAnUnusedPtKeyAnErrorWithNoOutput) {
  const auto strict = compile(path("extra_key.pt") + " --strict", "strict");
  EXPECT_NE(strict.exit_code, 0);
  EXPECT_CONTAINS(strict.err, "'ema.decay'");
  EXPECT_FALSE(std::filesystem::exists(path("strict.ntb")));
  const auto keys = cli::run("inspect " + path("extra_key.pt") + " --model tiny --keys --strict");
  EXPECT_NE(keys.exit_code, 0);
  EXPECT_CONTAINS(keys.err, "1 unused under --strict");
  const auto lenient = compile(path("extra_key.pt"), "lenient");
  ASSERT_EQ(lenient.exit_code, 0) << lenient.err;
  EXPECT_CONTAINS(lenient.err, "tensor 'ema.decay' is not used by the model");
  EXPECT_EQ(cli::read_file(path("lenient.ntb")), plain_binary());
}

TEST_F(PtKeysCli, AHostilePtFailsOnTheCommandLineWithNoOutputFileAndRunsNothing) {
  const std::pair<const char*, const char*> hostile[] = {
      {"global_os_system.pt", "GLOBAL 'os.system'"},
      {"builtins_eval.pt", "'builtins.eval'"},
      {"posix_system_stack_global.pt", "'posix.system'"},
      {"huge_memo.pt", "memo index"},
      {"deep_stack.pt", "stack deeper than"},
      {"self_containing_list.pt", "nest deeper than"},
      {"truncated.pt", "not a readable zip archive"},
      {"zip_bomb.pt", "a zip bomb"},
      {"short_storage.pt", "but the entry holds"},
      {"view_outside_storage.pt", "outside its storage"},
      {"big_endian.pt", "big-endian"},
      {"legacy.pt", "torch.save(model.state_dict(), path)"}};
  for (const auto& [file, named] : hostile) {
    const std::string out = path(std::string(file) + ".ntb");
    const auto r = cli::run("compile " + pt_files_ + "/" + file + " --model tiny -o " + out);
    EXPECT_NE(r.exit_code, 0) << file;
    EXPECT_CONTAINS(r.err, "error: cannot read");
    EXPECT_CONTAINS(r.err, named);
    EXPECT_FALSE(std::filesystem::exists(out)) << file;
  }
  for (const char* marker : {"ran_os_system", "ran_eval", "ran_stack_global"})
    EXPECT_FALSE(std::filesystem::exists(pt_files_ + "/" + marker)) << marker;
}

}  // namespace
