// The .pt reader on checkpoints torch.save wrote (write_pt_files.py): every dtype, views, nested
// and Lightning-style dicts, every pickle protocol, and the same weights as safetensors.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/load_model.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "ir/printer.h"
#include "tests/compiler/frontend/pt/pt_files.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

using frontend::Checkpoint;
using frontend::CheckpointOptions;
using testing_helpers::message_of;

const std::vector<double> kFloats{-1, -0.5, 0, 0.5, 1, 1.5};
const std::vector<double> kSigned{-2, -1, 0, 1, 2, 3};
const std::vector<double> kUnsigned{0, 1, 2, 3, 4, 5};

std::string skipped_what(const Checkpoint& c, const std::string& key) {
  for (const auto& s : c.skipped)
    if (s.key == key) return s.what;
  return "(not skipped)";
}

std::vector<std::string> skipped_keys(const Checkpoint& c) {
  std::vector<std::string> keys;
  for (const auto& s : c.skipped) keys.push_back(s.key);
  return keys;
}

TEST(PtReader, ReadsEveryDtypeNeurotileReadsWithItsValuesAndSkipsTheOthersNamingTheirDtype) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint c = frontend::read_checkpoint(dir + "/dtypes.pt");
  EXPECT_EQ(c.format, "pt");
  EXPECT_EQ(c.state_dict_key, "");
  const std::vector<std::pair<std::string, ir::DType>> floats{
      {"f32", ir::DType::f32}, {"f64", ir::DType::f64}, {"f16", ir::DType::f16},
      {"bf16", ir::DType::bf16}, {"parameter", ir::DType::f32}};
  for (const auto& [key, dtype] : floats) {
    ASSERT_TRUE(c.tensors.count(key)) << key;
    EXPECT_EQ(c.tensors.at(key).dtype, dtype) << key;
    EXPECT_EQ(c.tensors.at(key).shape, (ir::Shape{2, 3})) << key;
    EXPECT_EQ(c.tensors.at(key).data, kFloats) << key;
  }
  for (const auto& [key, dtype] : std::vector<std::pair<std::string, ir::DType>>{
           {"i8", ir::DType::i8}, {"i32", ir::DType::i32}, {"i64", ir::DType::i64}}) {
    EXPECT_EQ(c.tensors.at(key).dtype, dtype) << key;
    EXPECT_EQ(c.tensors.at(key).data, kSigned) << key;
  }
  EXPECT_EQ(c.tensors.at("u8").dtype, ir::DType::u8);
  EXPECT_EQ(c.tensors.at("u8").data, kUnsigned);
  EXPECT_EQ(c.tensors.at("scalar").shape, ir::Shape{});
  EXPECT_EQ(c.tensors.at("scalar").data, std::vector<double>{2.5});
  EXPECT_EQ(c.tensors.at("empty").shape, (ir::Shape{0, 3}));
  EXPECT_TRUE(c.tensors.at("empty").data.empty());
  EXPECT_EQ(skipped_keys(c), (std::vector<std::string>{"bool", "i16", "complex64"}));
  EXPECT_CONTAINS(skipped_what(c, "bool"), "tensor bool [2, 3] (dtype bool is not read");
  EXPECT_CONTAINS(skipped_what(c, "i16"), "tensor i16 [2, 3]");
  EXPECT_CONTAINS(skipped_what(c, "complex64"), "tensor complex64 [2]");
}

TEST(PtReader, ViewsTransposesAndExpandedTensorsAreMaterialisedFromTheirSharedStorage) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint c = frontend::read_pt(dir + "/views.pt");
  // base = arange(12).reshape(3, 4), all views of one storage.
  EXPECT_EQ(c.tensors.at("base").data,
            (std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11}));
  EXPECT_EQ(c.tensors.at("row").data, (std::vector<double>{4, 5, 6, 7}));
  EXPECT_EQ(c.tensors.at("transposed").shape, (ir::Shape{4, 3}));
  EXPECT_EQ(c.tensors.at("transposed").data,
            (std::vector<double>{0, 4, 8, 1, 5, 9, 2, 6, 10, 3, 7, 11}));
  EXPECT_EQ(c.tensors.at("column").data, (std::vector<double>{2, 6, 10}));
  EXPECT_EQ(c.tensors.at("expanded").data, (std::vector<double>{7, 7, 7}));
}

TEST(PtReader, NestedDictsAreFlattenedWithDots) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint c = frontend::read_checkpoint(dir + "/nested.pth");
  std::vector<std::string> keys;
  for (const auto& [key, tensor] : c.tensors) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"encoder.bias", "encoder.layer.weight", "head.weight"}));
  EXPECT_EQ(c.tensors.at("encoder.layer.weight").data, kFloats);
  EXPECT_TRUE(c.skipped.empty());
}

TEST(PtReader, LightningCheckpointTakesItsStateDictAndListsEveryOtherEntryAsSkipped) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint c = frontend::read_checkpoint(dir + "/lightning.ckpt");
  EXPECT_EQ(c.state_dict_key, "state_dict");
  std::vector<std::string> keys;
  for (const auto& [key, tensor] : c.tensors) keys.push_back(key);
  EXPECT_EQ(keys, (std::vector<std::string>{"0.bias", "0.weight", "1.bias",
                                            "1.num_batches_tracked", "1.running_mean",
                                            "1.running_var", "1.weight"}));
  EXPECT_EQ(c.tensors.at("0.weight").shape, (ir::Shape{2, 3}));
  EXPECT_EQ(c.tensors.at("1.num_batches_tracked").dtype, ir::DType::i64);
  EXPECT_EQ(c.tensors.at("1.num_batches_tracked").data, std::vector<double>{1});
  EXPECT_EQ(skipped_keys(c),
            (std::vector<std::string>{"epoch", "global_step", "pytorch-lightning_version",
                                      "optimizer_states", "lr_schedulers", "hyper_parameters"}));
  EXPECT_EQ(skipped_what(c, "epoch"), "int 3");
  EXPECT_EQ(skipped_what(c, "pytorch-lightning_version"), "string '1.9.0'");
  // Adam's exp_avg and exp_avg_sq of the 4 parameters, and its step counters (tensors in 1.13).
  EXPECT_EQ(skipped_what(c, "optimizer_states"), "list of 1 item (12 tensors)");
  EXPECT_EQ(skipped_what(c, "hyper_parameters"), "dict of 3 entries");
}

TEST(PtReader, DdpModulePrefixIsKeptForLoadModelToStrip) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint c = frontend::read_checkpoint(dir + "/ddp.pt");
  EXPECT_EQ(c.state_dict_key, "model");
  EXPECT_TRUE(c.tensors.count("module.encoder.weight"));
  EXPECT_TRUE(c.tensors.count("module.encoder.bias"));
  EXPECT_EQ(skipped_keys(c), std::vector<std::string>{"epoch"});
}

TEST(PtReader, EveryPickleProtocolFrom2To5ReadsTheSameTensors) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint reference = frontend::read_pt(dir + "/views.pt");
  for (int protocol = 2; protocol <= 5; ++protocol) {
    const Checkpoint c = frontend::read_pt(dir + "/protocol" + std::to_string(protocol) + ".pt");
    ASSERT_EQ(c.tensors.size(), reference.tensors.size()) << protocol;
    for (const auto& [key, tensor] : reference.tensors) {
      EXPECT_EQ(c.tensors.at(key).shape, tensor.shape) << protocol << " " << key;
      EXPECT_EQ(c.tensors.at(key).data, tensor.data) << protocol << " " << key;
    }
  }
}

TEST(PtReader, ADeflatedArchiveReadsTheSameTensorsAsTheStoredOne) {
  REQUIRE_PT_FILES(dir);
  const Checkpoint stored = frontend::read_pt(dir + "/views.pt");
  const Checkpoint deflated = frontend::read_pt(dir + "/deflated.pt");
  ASSERT_EQ(deflated.tensors.size(), stored.tensors.size());
  for (const auto& [key, tensor] : stored.tensors)
    EXPECT_EQ(deflated.tensors.at(key).data, tensor.data) << key;
}

TEST(PtReader, DigitsInTheStateDictKeyIndexListsAndMatchIntegerKeys) {
  REQUIRE_PT_FILES(dir);
  CheckpointOptions options;
  // Adam's state: {param index: {"step", "exp_avg", "exp_avg_sq"}} in the first optimizer.
  options.state_dict_key = "optimizer_states.0.state";
  const Checkpoint c = frontend::read_pt(dir + "/lightning.ckpt", options);
  EXPECT_EQ(c.tensors.size(), 12u);
  EXPECT_EQ(c.tensors.at("0.exp_avg").shape, (ir::Shape{2, 3}));
  EXPECT_EQ(c.tensors.at("3.exp_avg_sq").shape, ir::Shape{2});
  std::vector<std::string> keys = skipped_keys(c);
  EXPECT_EQ(keys.front(), "epoch");
  EXPECT_NE(std::find(keys.begin(), keys.end(), "optimizer_states.0.param_groups"), keys.end());
  EXPECT_NE(std::find(keys.begin(), keys.end(), "state_dict"), keys.end());
}

TEST(PtReader, StateDictKeyPicksTheNamedDictAndListsItsSiblingsAsSkipped) {
  REQUIRE_PT_FILES(dir);
  const std::string path = dir + "/two_dicts.pt";
  EXPECT_EQ(frontend::read_pt(path).tensors.at("w").data, (std::vector<double>{1, 1}));
  CheckpointOptions options;
  options.state_dict_key = "model_ema";
  const Checkpoint c = frontend::read_pt(path, options);
  EXPECT_EQ(c.state_dict_key, "model_ema");
  EXPECT_EQ(c.tensors.at("w").data, (std::vector<double>{0, 0}));
  EXPECT_EQ(skipped_keys(c), (std::vector<std::string>{"state_dict", "config"}));
  EXPECT_EQ(skipped_what(c, "state_dict"), "dict of 1 entry (1 tensor)");
  options.state_dict_key = "";
  const Checkpoint top = frontend::read_pt(path, options);
  EXPECT_EQ(top.tensors.count("state_dict.w") + top.tensors.count("model_ema.w"), 2u);
}

TEST(PtReader, AStateDictKeyThatIsNotThereListsTheEntriesAtThatLevel) {
  REQUIRE_PT_FILES(dir);
  CheckpointOptions options;
  options.state_dict_key = "state_dict.encoder";
  const std::string message = message_of([&] { frontend::read_pt(dir + "/two_dicts.pt", options); });
  EXPECT_CONTAINS(message, "two_dicts.pt");
  EXPECT_CONTAINS(message, "--state-dict-key 'state_dict.encoder': 'state_dict' has no entry "
                           "'encoder'");
  EXPECT_CONTAINS(message, "its entries: 'w'");
}

TEST(PtReader, NoDictOfTensorsWhereWeightsAreLookedForListsTheDictsThatHoldTensors) {
  REQUIRE_PT_FILES(dir);
  const std::string message = message_of([&] { frontend::read_pt(dir + "/unnamed_weights.pt"); });
  EXPECT_CONTAINS(message, "no dict of tensors where the weights are looked for");
  EXPECT_CONTAINS(message, "the dicts that hold tensors: 'weights.a'");
  EXPECT_CONTAINS(message, "--state-dict-key");
  CheckpointOptions options;
  options.state_dict_key = "weights";
  EXPECT_EQ(frontend::read_pt(dir + "/unnamed_weights.pt", options).tensors.count("a.w"), 1u);
}

TEST(PtReader, GlobalsOutsideTheAllowListAreRefusedNamingAllowGlobalAndAreInertRecordsWhenAllowed) {
  REQUIRE_PT_FILES(dir);
  const std::string path = dir + "/namespace.pt";
  const std::string message = message_of([&] { frontend::read_pt(path); });
  EXPECT_CONTAINS(message, "entry 'namespace/data.pkl', byte ");
  EXPECT_CONTAINS(message, "GLOBAL 'argparse.Namespace' while building 'args'");
  EXPECT_CONTAINS(message, "--allow-global argparse.Namespace");
  CheckpointOptions options;
  options.inert_globals = {"argparse.Namespace"};
  EXPECT_CONTAINS(message_of([&] { frontend::read_pt(path, options); }),
                  "GLOBAL '__main__.AttributeDict' while building 'hyper_parameters'");
  options.inert_globals.push_back("__main__.AttributeDict");
  const Checkpoint c = frontend::read_pt(path, options);
  EXPECT_EQ(c.tensors.at("w").data, (std::vector<double>{1, 1}));
  EXPECT_EQ(skipped_what(c, "args"), "argparse.Namespace record (inert, never called)");
  EXPECT_EQ(skipped_what(c, "hyper_parameters"),
            "__main__.AttributeDict record (inert, never called) (1 tensor)");
}

TEST(PtReader, LegacyFormatIsRefusedWithTheResaveRecipe) {
  REQUIRE_PT_FILES(dir);
  const std::string message = message_of([&] { frontend::read_pt(dir + "/legacy.pt"); });
  EXPECT_CONTAINS(message, "legacy.pt");
  EXPECT_CONTAINS(message, "legacy format");
  EXPECT_CONTAINS(message, "torch.save(model.state_dict(), path)");
}

TEST(PtReader, ReadPtBufferReadsWhatReadPtReadsFromTheFile) {
  REQUIRE_PT_FILES(dir);
  const std::string bytes = testing_helpers::read_file(dir + "/lightning.ckpt");
  const Checkpoint from_file = frontend::read_pt(dir + "/lightning.ckpt");
  const Checkpoint from_memory = frontend::read_pt_buffer(bytes, "memory.pt");
  EXPECT_EQ(from_memory.path, "memory.pt");
  ASSERT_EQ(from_memory.tensors.size(), from_file.tensors.size());
  for (const auto& [key, tensor] : from_file.tensors)
    EXPECT_EQ(from_memory.tensors.at(key).data, tensor.data) << key;
  EXPECT_EQ(from_memory.skipped.size(), from_file.skipped.size());
}

TEST(PtReader, PtAndSafetensorsOfTheSameWeightsGiveIdenticalTensorsAndIdenticalTinyGraphs) {
  REQUIRE_PT_FILES(dir);
  const frontend::ModelConfig config = frontend::load_model_config("tiny");
  const frontend::SyntheticCheckpoint synthetic =
      frontend::make_synthetic_checkpoint(config, 3, 2, frontend::SieForm::training);
  const std::string tiny_dir = testing_paths::temp_dir("pt-tiny");
  const std::string safetensors = tiny_dir + "/tiny.safetensors";
  const std::string pt = tiny_dir + "/tiny.pt";
  frontend::write_safetensors(safetensors, synthetic.tensors, synthetic.metadata);
  ASSERT_EQ(pt_testing::convert_to_pt(safetensors, pt), 0) << testing_helpers::read_file(pt + ".log");
  const Checkpoint a = frontend::read_checkpoint(safetensors);
  const Checkpoint b = frontend::read_checkpoint(pt);
  EXPECT_EQ(b.state_dict_key, "state_dict");
  ASSERT_EQ(a.tensors.size(), b.tensors.size());
  for (const auto& [key, tensor] : a.tensors) {
    ASSERT_TRUE(b.tensors.count(key)) << key;
    EXPECT_EQ(b.tensors.at(key).shape, tensor.shape) << key;
    EXPECT_EQ(b.tensors.at(key).dtype, tensor.dtype) << key;
    EXPECT_EQ(b.tensors.at(key).data, tensor.data) << key;
  }
  std::ostringstream warnings;
  const auto from_safetensors = frontend::load_model(safetensors, "tiny", true, warnings);
  const auto from_pt = frontend::load_model(pt, "tiny", true, warnings);
  EXPECT_EQ(ir::print(from_pt.graph), ir::print(from_safetensors.graph));
  EXPECT_EQ(warnings.str(), "");
}

}  // namespace
