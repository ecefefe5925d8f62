#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <limits>
#include <sstream>

#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"
#include "tests/test_paths.h"

namespace {

namespace fs = std::filesystem;
using frontend::Checkpoint;
using frontend::CheckpointReader;

Checkpoint make_checkpoint(std::initializer_list<std::pair<const std::string, ir::Shape>> shapes) {
  Checkpoint c;
  c.path = "model.safetensors";
  for (const auto& [key, shape] : shapes) c.tensors[key] = ir::make_tensor(shape, 0.5);
  return c;
}

// Runs `f`, expecting an ir::Error containing every fragment; returns its message.
template <typename F>
std::string expect_error(F&& f, std::initializer_list<std::string> fragments) {
  try {
    f();
  } catch (const ir::Error& e) {
    const std::string message = e.what();
    for (const std::string& fragment : fragments)
      EXPECT_NE(message.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << message;
    return message;
  }
  ADD_FAILURE() << "no ir::Error";
  return {};
}

TEST(CheckpointReader, TakeReturnsTheTensorAndMarksItUsed) {
  const Checkpoint c = make_checkpoint({{"a", {2, 3}}, {"b", {4}}});
  CheckpointReader reader(c);
  EXPECT_TRUE(reader.has("a"));
  EXPECT_FALSE(reader.has("z"));
  EXPECT_EQ(reader.unused_keys(), (std::vector<std::string>{"a", "b"}));
  const ir::Tensor& a = reader.take("a", {2, 3});
  EXPECT_EQ(&a, &c.tensors.at("a"));
  EXPECT_EQ(reader.unused_keys(), (std::vector<std::string>{"b"}));
  reader.take("b", {4});
  EXPECT_TRUE(reader.unused_keys().empty());
  std::ostringstream warnings;
  EXPECT_NO_THROW(reader.finish(true, warnings));
  EXPECT_EQ(warnings.str(), "");
}

TEST(CheckpointReader, MissingKeyErrorNamesTheKeyTheFileAndTheClosestNames) {
  const Checkpoint c = make_checkpoint({{"blocks.0.attn.q.weight", {4, 4}},
                                        {"blocks.0.attn.k.weight", {4, 4}},
                                        {"blocks.1.attn.q.weight", {4, 4}},
                                        {"blocks.0.mlp.fc1.weight", {4, 4}},
                                        {"head.weight", {2, 4}},
                                        {"head.bias", {2}},
                                        {"embed.table", {8, 4}}});
  CheckpointReader reader(c);
  const std::string message = expect_error(
      [&] { reader.take("blocks.0.attn.v.weight", {4, 4}); },
      {"'blocks.0.attn.v.weight'", "model.safetensors", "'blocks.0.attn.k.weight'",
       "'blocks.0.attn.q.weight'", "'blocks.1.attn.q.weight'", "--model"});
  // Five names at most, and the far-off ones are not among them.
  EXPECT_EQ(message.find("'embed.table'"), std::string::npos) << message;
  EXPECT_EQ(message.find("'head.bias'"), std::string::npos) << message;
}

TEST(CheckpointReader, MissingKeyInAnEmptyCheckpointSaysItHoldsNoTensors) {
  const Checkpoint c = make_checkpoint({});
  CheckpointReader reader(c);
  expect_error([&] { reader.take("w", {1}); }, {"'w'", "no tensors"});
}

TEST(ClosestNames, RanksByEditDistanceThenNameAndReturnsAtMostCount) {
  const std::vector<std::string> keys = {"abcd", "abce", "xbcd", "zzzz", "abc", "abcdef", "a"};
  EXPECT_EQ(frontend::closest_names("abcd", keys, 5),
            (std::vector<std::string>{"abcd", "abc", "abce", "xbcd", "abcdef"}));
  EXPECT_EQ(frontend::closest_names("abcd", keys, 2), (std::vector<std::string>{"abcd", "abc"}));
  EXPECT_EQ(frontend::closest_names("abcd", keys).size(), 5u);
  EXPECT_EQ(frontend::closest_names("abcd", {"b", "a"}, 5), (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(frontend::closest_names("abcd", {}, 5).empty());
}

TEST(CheckpointReader, WrongShapeErrorGivesTheExpectedAndTheFoundShape) {
  const Checkpoint c = make_checkpoint({{"proj.weight", {64, 32}}});
  CheckpointReader reader(c);
  expect_error([&] { reader.take("proj.weight", {32, 64}); },
               {"'proj.weight'", "model.safetensors", "expected [32, 64], found [64, 32]", "--model"});
  EXPECT_EQ(reader.unused_keys(), (std::vector<std::string>{"proj.weight"}));
}

TEST(CheckpointReader, NonFiniteValueErrorGivesTheKeyTheFlatIndexAndTheValue) {
  Checkpoint c = make_checkpoint({{"w", {3, 4}}, {"v", {2}}, {"u", {2}}});
  c.tensors["w"].data[7] = std::nan("");
  c.tensors["w"].data[9] = std::numeric_limits<double>::infinity();
  c.tensors["v"].data[1] = -std::numeric_limits<double>::infinity();
  c.tensors["u"].data[0] = std::numeric_limits<double>::max();  // large but finite: fine
  CheckpointReader reader(c);
  expect_error([&] { reader.take("w", {3, 4}); }, {"'w'", "model.safetensors", "nan", "flat index 7"});
  expect_error([&] { reader.take("v", {2}); }, {"'v'", "-inf", "flat index 1"});
  EXPECT_NO_THROW(reader.take("u", {2}));
}

TEST(CheckpointReader, StrictFinishFailsListingTheUnusedKeysAndHowToProceed) {
  const Checkpoint c = make_checkpoint({{"used", {1}}, {"extra.a", {1}}, {"extra.b", {1}}});
  CheckpointReader reader(c);
  reader.take("used", {1});
  std::ostringstream warnings;
  const std::string message =
      expect_error([&] { reader.finish(true, warnings); },
                   {"model.safetensors", "2 tensors", "'extra.a'", "'extra.b'", "--strict=false"});
  EXPECT_EQ(message.find("'used'"), std::string::npos);
  EXPECT_EQ(warnings.str(), "");
}

TEST(CheckpointReader, NonStrictFinishWarnsOneLinePerUnusedKey) {
  const Checkpoint c = make_checkpoint({{"used", {1}}, {"extra.a", {1}}, {"extra.b", {1}}});
  CheckpointReader reader(c);
  reader.take("used", {1});
  std::ostringstream warnings;
  EXPECT_NO_THROW(reader.finish(false, warnings));
  std::istringstream lines(warnings.str());
  std::vector<std::string> got;
  for (std::string line; std::getline(lines, line);) got.push_back(line);
  ASSERT_EQ(got.size(), 2u) << warnings.str();
  EXPECT_NE(got[0].find("'extra.a'"), std::string::npos);
  EXPECT_NE(got[1].find("'extra.b'"), std::string::npos);
  for (const std::string& line : got) EXPECT_NE(line.find("model.safetensors"), std::string::npos);
}

TEST(CheckpointReader, NumBatchesTrackedKeysNeverFailOrWarnInFinish) {
  const Checkpoint c = make_checkpoint({{"bn.weight", {2}}, {"bn.num_batches_tracked", {}},
                                        {"stem.bn.num_batches_tracked", {}}});
  CheckpointReader reader(c);
  reader.take("bn.weight", {2});
  std::ostringstream warnings;
  EXPECT_NO_THROW(reader.finish(true, warnings));
  EXPECT_NO_THROW(reader.finish(false, warnings));
  EXPECT_EQ(warnings.str(), "");
}

class ReadCheckpoint : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing_paths::temp_dir("checkpoint"); }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  std::string dir_;
};

TEST_F(ReadCheckpoint, SafetensorsExtensionReadsTheFileInAnyLetterCase) {
  for (const std::string name : {"m.safetensors", "M.SafeTensors"}) {
    const std::string path = (fs::path(dir_) / name).string();
    frontend::write_safetensors(path, {{"w", ir::make_tensor({2}, 1.5)}}, {{"format", "pt"}});
    const Checkpoint c = frontend::read_checkpoint(path);
    EXPECT_EQ(c.path, path);
    EXPECT_EQ(c.tensors.at("w").data, (std::vector<double>{1.5, 1.5}));
    EXPECT_EQ(c.metadata.at("format"), "pt");
  }
}

TEST_F(ReadCheckpoint, PyTorchExtensionsAreReadAsPyTorchCheckpoints) {
  for (const std::string name : {"model.pt", "model.PTH", "last.ckpt"})
    expect_error([&] { frontend::read_checkpoint(name); },
                 {"cannot read PyTorch checkpoint '" + name + "'", "cannot be opened"});
}

TEST_F(ReadCheckpoint, SafetensorsRefusesAllowGlobalAsItHoldsNoPythonObjects) {
  const std::string path = (fs::path(dir_) / "g.safetensors").string();
  frontend::write_safetensors(path, {{"w", ir::make_tensor({1}, 1.0)}});
  frontend::CheckpointOptions options;
  options.inert_globals = {"argparse.Namespace"};
  expect_error([&] { frontend::read_checkpoint(path, options); },
               {"--allow-global 'argparse.Namespace'", "drop --allow-global"});
}

TEST_F(ReadCheckpoint, OtherExtensionsAreRefusedListingTheSupportedOnes) {
  expect_error([&] { frontend::read_checkpoint("weights.bin"); },
               {"weights.bin", "'.bin'", "supported extensions: .safetensors, .pt, .pth, .ckpt"});
  expect_error([&] { frontend::read_checkpoint("weights"); },
               {"no file extension", "supported extensions: .safetensors"});
}

}  // namespace
