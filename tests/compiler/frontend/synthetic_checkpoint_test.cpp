#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/load_model.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "tests/test_paths.h"

namespace {

using frontend::make_synthetic_checkpoint;
using frontend::SieForm;

std::string bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(SyntheticCheckpoint, EveryNeuronLayerOfTinyFiresBetween2And40Percent) {
  const auto config = frontend::load_model_config("tiny");
  for (uint64_t seed : {1, 2, 3}) {
    const auto ckpt = make_synthetic_checkpoint(config, seed, 2, SieForm::training);
    ASSERT_FALSE(ckpt.firing.empty());
    for (const auto& f : ckpt.firing) {
      EXPECT_GE(f.firing_rate, 0.02) << "seed " << seed << " " << f.name;
      EXPECT_LE(f.firing_rate, 0.40) << "seed " << seed << " " << f.name;
    }
  }
}

TEST(SyntheticCheckpoint, SameSeedGivesTheSameBytes) {
  const auto config = frontend::load_model_config("tiny");
  const std::string dir = testing_paths::temp_dir("synthetic");
  for (const char* name : {"a", "b"}) {
    const auto ckpt = make_synthetic_checkpoint(config, 7, 1, SieForm::fused);
    frontend::write_safetensors(dir + "/" + name + ".safetensors", ckpt.tensors, ckpt.metadata);
  }
  EXPECT_EQ(bytes_of(dir + "/a.safetensors"), bytes_of(dir + "/b.safetensors"));
  const auto other = make_synthetic_checkpoint(config, 8, 1, SieForm::fused);
  frontend::write_safetensors(dir + "/c.safetensors", other.tensors, other.metadata);
  EXPECT_NE(bytes_of(dir + "/a.safetensors"), bytes_of(dir + "/c.safetensors"));
  std::filesystem::remove_all(dir);
}

TEST(SyntheticCheckpoint, WrittenCheckpointLoadsWithItsEmbeddedConfigAndNoUnusedKeys) {
  const auto config = frontend::load_model_config("tiny");
  const std::string dir = testing_paths::temp_dir("synthetic-load");
  const auto ckpt = make_synthetic_checkpoint(config, 3, 1, SieForm::training);
  frontend::write_safetensors(dir + "/t.safetensors", ckpt.tensors, ckpt.metadata);
  std::ostringstream warnings;
  const auto loaded = frontend::load_model(dir + "/t.safetensors", std::nullopt, true, warnings);
  EXPECT_EQ(loaded.config.name, "tiny");
  EXPECT_EQ(warnings.str(), "");
  std::filesystem::remove_all(dir);
}

}  // namespace
