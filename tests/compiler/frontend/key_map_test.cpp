// --rename rules: how a rules file is read, which rule renames a key, how a wrapper prefix is
// found, and that two keys given one name are refused naming both.
#include "compiler/frontend/key_map.h"

#include <gtest/gtest.h>

#include <fstream>

#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

using frontend::map_keys;
using frontend::parse_rename_rules;
using frontend::rename_key;
using frontend::strippable_prefixes;
using testing_helpers::message_of;

frontend::Checkpoint checkpoint_of(const std::vector<std::string>& keys) {
  std::map<std::string, ir::Tensor> tensors;
  for (size_t i = 0; i < keys.size(); ++i)
    tensors.emplace(keys[i], ir::make_tensor({1}, static_cast<double>(i)));
  return frontend::in_memory_checkpoint("ckpt", std::move(tensors));
}

TEST(RenameRules, SkipCommentsAndBlankLinesAndTrimBothSides) {
  const auto rules = parse_rename_rules(
      "# a comment\n\n   ^encoder\\.(.*)   ->   sve.$1  \n  # indented comment\n^module\\. ->\n",
      "r.txt");
  ASSERT_EQ(rules.rules.size(), 2u);
  EXPECT_EQ(rules.rules[0].pattern, "^encoder\\.(.*)");
  EXPECT_EQ(rules.rules[0].replacement, "sve.$1");
  EXPECT_EQ(rules.rules[0].where, "r.txt:3");
  EXPECT_EQ(rules.rules[1].replacement, "");
  EXPECT_EQ(rules.rules[1].where, "r.txt:5");
}

TEST(RenameRules, ABadRegexNamesTheFileAndLine) {
  const std::string m = message_of([] { parse_rename_rules("a -> b\n\nfoo(bar -> x\n", "r.txt"); });
  EXPECT_CONTAINS(m, "r.txt:3");
  EXPECT_CONTAINS(m, "bad regular expression 'foo(bar'");
}

TEST(RenameRules, ALineWithoutAnArrowOrWithoutARegexNamesTheFileAndLine) {
  EXPECT_CONTAINS(message_of([] { parse_rename_rules("x\n", "r.txt"); }), "r.txt:1: 'x' has no '->'");
  EXPECT_CONTAINS(message_of([] { parse_rename_rules("\n -> y\n", "r.txt"); }),
                  "r.txt:2: the rule has no REGEX");
}

TEST(RenameRules, AMissingFileIsNamed) {
  EXPECT_CONTAINS(message_of([] { frontend::read_rename_rules("/nonexistent/rules.txt"); }),
                  "cannot read the rename rules '/nonexistent/rules.txt'");
}

TEST(RenameRules, TheFirstMatchingRuleWinsAndTheLaterAreNotTried) {
  const auto rules = parse_rename_rules("^a\\.(.*) -> b.$1\n^b\\. -> c.\n", "r.txt");
  int used = -2;
  EXPECT_EQ(rename_key(rules, "a.x", &used), "b.x");  // not then c.x
  EXPECT_EQ(used, 0);
  EXPECT_EQ(rename_key(rules, "b.y", &used), "c.y");
  EXPECT_EQ(used, 1);
  EXPECT_EQ(rename_key(rules, "z.y", &used), "z.y");
  EXPECT_EQ(used, -1);
}

TEST(RenameRules, EveryMatchInTheKeyIsReplaced) {
  const auto rules = parse_rename_rules("_ -> .\n", "r.txt");
  EXPECT_EQ(rename_key(rules, "layer_1_weight"), "layer.1.weight");
}

TEST(PrefixDetection, OffersEveryRunOfWrapperPrefixesAllKeysShare) {
  EXPECT_EQ(strippable_prefixes({"module.model.a", "module.model.b"}),
            (std::vector<std::string>{"", "module.", "module.model."}));
  EXPECT_EQ(strippable_prefixes({"_orig_mod.a", "_orig_mod.b.c"}),
            (std::vector<std::string>{"", "_orig_mod."}));
  EXPECT_EQ(strippable_prefixes({"module.a", "b"}), (std::vector<std::string>{""}));
  EXPECT_EQ(strippable_prefixes({"sve.a", "sie.b"}), (std::vector<std::string>{""}));
}

TEST(MapKeys, StripsThePrefixThenRenamesAndRecordsTheFileKeys) {
  auto c = checkpoint_of({"module.encoder.w", "module.head.b"});
  const auto rules = parse_rename_rules("^encoder\\. -> sve.\n", "r.txt");
  const auto report = map_keys(c, "module.", rules);
  EXPECT_EQ(report.prefix, "module.");
  EXPECT_EQ(report.rule_matches, (std::vector<int64_t>{1}));
  ASSERT_EQ(c.tensors.size(), 2u);
  EXPECT_EQ(c.tensors.at("sve.w").data[0], 0);  // the tensor moved with its key
  EXPECT_EQ(c.tensors.at("head.b").data[0], 1);
  EXPECT_EQ(c.original_keys.at("sve.w"), "module.encoder.w");
  EXPECT_EQ(c.original_keys.at("head.b"), "module.head.b");
}

TEST(MapKeys, TwoKeysRenamedToOneNameAreRefusedNamingBoth) {
  auto c = checkpoint_of({"enc.w", "encoder.w"});
  const auto rules = parse_rename_rules("^encoder\\. -> enc.\n", "r.txt");
  const std::string m = message_of([&] { map_keys(c, "", rules); });
  EXPECT_CONTAINS(m, "'enc.w'");
  EXPECT_CONTAINS(m, "'encoder.w' by the rule r.txt:1");
  EXPECT_CONTAINS(m, "both renamed to 'enc.w'");
}

TEST(MapKeys, AKeyRenamedToNothingIsRefused) {
  auto c = checkpoint_of({"w"});
  EXPECT_CONTAINS(message_of([&] { map_keys(c, "", parse_rename_rules("^w$ ->\n", "r.txt")); }),
                  "key 'w' is renamed to the empty name by the rule r.txt:1");
}

}  // namespace
