#include <gtest/gtest.h>

#include <string>

#include "compiler/frontend/model_config.h"
#include "ir/error.h"

namespace {

using frontend::load_model_config;
using frontend::parse_model_config;

std::string error_of(const std::string& text) {
  try {
    parse_model_config(text, "test");
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

TEST(ModelConfig, ShippedConfigsLoadWithThePaperShapes) {
  const auto libero = load_model_config("libero");
  EXPECT_EQ(libero.visual_tokens(), 392);  // 2 views x 14 x 14 (paper appendix SVE)
  EXPECT_EQ(libero.text_tokens, 21);
  EXPECT_EQ(libero.sie->hidden, 768);
  EXPECT_EQ(libero.chunk, 12);
  EXPECT_EQ(libero.action_dim, 7);
  const auto metaworld = load_model_config("metaworld");
  EXPECT_EQ(metaworld.visual_tokens(), 196);
  EXPECT_EQ(metaworld.action_dim, 4);
  const auto tiny = load_model_config("tiny");
  EXPECT_EQ(tiny.visual_tokens(), 128);  // 2 views x 8 x 8
  EXPECT_EQ(load_model_config("sdt_v3_l").kind, frontend::ModelConfig::Kind::sve_classifier);
  EXPECT_EQ(load_model_config("smoothspike_base").kind, frontend::ModelConfig::Kind::sie_encoder);
}

TEST(ModelConfig, UnknownKeyIsAnErrorNamingIt) {
  std::string text = load_model_config("tiny").json_text;
  text.insert(text.find('{') + 1, "\"tempo\": 3,");
  EXPECT_NE(error_of(text).find("'tempo'"), std::string::npos) << error_of(text);
}

TEST(ModelConfig, ImpossibleValuesAreErrorsNamingTheKey) {
  const std::string tiny = load_model_config("tiny").json_text;
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = tiny;
    const auto at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return t.replace(at, from.size(), to);
  };
  EXPECT_NE(error_of(replaced("\"T\": 4", "\"T\": 0")).find("'T'"), std::string::npos);
  EXPECT_NE(error_of(replaced("\"tau\": 2.0", "\"tau\": -1")).find("neuron.tau"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("\"heads\": 4", "\"heads\": 5")).find("sie.heads"),
            std::string::npos);
  EXPECT_NE(error_of(replaced("\"out_channels\": 32", "\"out_channels\": 33")).find("out_channels"),
            std::string::npos);
  EXPECT_NE(error_of("{not json").find("not valid JSON"), std::string::npos);
}

TEST(ModelConfig, UnknownModelNameListsTheKnownOnes) {
  try {
    load_model_config("liberoo");
    FAIL();
  } catch (const ir::Error& e) {
    EXPECT_NE(std::string(e.what()).find("libero"), std::string::npos) << e.what();
  }
}

}  // namespace
