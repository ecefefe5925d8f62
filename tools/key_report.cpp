#include "tools/key_report.h"

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "compiler/frontend/key_map.h"
#include "compiler/frontend/model_keys.h"
#include "ir/error.h"
#include "tools/report.h"

namespace tools {
namespace {

using nlohmann::json;

bool is_ignored_unused(const std::string& key) { return key.ends_with("num_batches_tracked"); }

bool all_finite(const ir::Tensor& tensor) {
  for (double v : tensor.data)
    if (!std::isfinite(v)) return false;
  return true;
}

std::string file_key_of(const frontend::Checkpoint& c, const std::string& key) {
  const auto it = c.original_keys.find(key);
  return it == c.original_keys.end() ? key : it->second;
}

std::string tensor_string(const ir::Tensor& t) {
  return fmt::format("{} {}", ir::dtype_name(t.dtype), ir::shape_string(t.shape));
}

json tensor_json(const frontend::Checkpoint& c, const std::string& key, const ir::Tensor& t) {
  return {{"key", key}, {"file_key", file_key_of(c, key)}, {"dtype", ir::dtype_name(t.dtype)},
          {"shape", t.shape}};
}

json header_json(const frontend::Checkpoint& c, const frontend::RenameRules& rules,
                 const frontend::KeyMapReport& mapping) {
  json rule_list = json::array();
  for (size_t i = 0; i < rules.rules.size(); ++i)
    rule_list.push_back({{"where", rules.rules[i].where},
                         {"regex", rules.rules[i].pattern},
                         {"replacement", rules.rules[i].replacement},
                         {"renamed", mapping.rule_matches[i]}});
  return {{"checkpoint", c.path}, {"format", c.format}, {"state_dict_key", c.state_dict_key},
          {"prefix_stripped", mapping.prefix}, {"rules", rule_list}};
}

void print_header(const frontend::Checkpoint& c, const frontend::RenameRules& rules,
                  const frontend::KeyMapReport& mapping) {
  fmt::print("checkpoint {} ({}{}): {} tensors, {} skipped entries\n", c.path, c.format,
             c.state_dict_key.empty() ? "" : ", weights under '" + c.state_dict_key + "'",
             c.tensors.size(), c.skipped.size());
  if (!mapping.prefix.empty())
    fmt::print("prefix '{}' stripped from every key\n", mapping.prefix);
  for (size_t i = 0; i < rules.rules.size(); ++i)
    fmt::print("rule {} '{}' -> '{}': renamed {} key{}\n", rules.rules[i].where,
               rules.rules[i].pattern, rules.rules[i].replacement, mapping.rule_matches[i],
               mapping.rule_matches[i] == 1 ? "" : "s");
}

void add_skipped(const frontend::Checkpoint& c, json& facts) {
  json skipped = json::array();
  if (!c.skipped.empty()) {
    Table table({"skipped entry", "what"});
    for (const frontend::SkippedEntry& s : c.skipped) {
      table.add({s.key, s.what});
      skipped.push_back({{"key", s.key}, {"what", s.what}});
    }
    fmt::print("\n{}", table.str());
  }
  facts["skipped"] = skipped;
}

// Without a model: every tensor (renamed by the rules) and every skipped entry.
void list_file_keys(frontend::Checkpoint& c, const frontend::RenameRules& rules,
                    const std::string& json_path) {
  const frontend::KeyMapReport mapping = frontend::map_keys(c, "", rules);
  print_header(c, rules, mapping);
  const bool renamed = !c.original_keys.empty();
  std::vector<std::string> header{"key", "dtype", "shape"};
  if (renamed) header.push_back("file key");
  Table table(header);
  json tensors = json::array();
  for (const auto& [key, t] : c.tensors) {
    std::vector<std::string> row{key, ir::dtype_name(t.dtype), ir::shape_string(t.shape)};
    if (renamed) row.push_back(file_key_of(c, key) == key ? "" : file_key_of(c, key));
    table.add(std::move(row));
    tensors.push_back(tensor_json(c, key, t));
  }
  fmt::print("\n{}", table.str());
  json facts = header_json(c, rules, mapping);
  facts["tensors"] = tensors;
  add_skipped(c, facts);
  write_json(json_path, facts);
}

// Missing x unused key pairs compared by edit distance at most (about a quarter second).
constexpr size_t kMaxSuggestionPairs = 100000;

struct Counts {
  int64_t matched = 0, renamed = 0, missing = 0, mismatch = 0, non_finite = 0, unused = 0;
};

}  // namespace

void inspect_keys(const std::string& checkpoint_path, const std::optional<std::string>& model,
                  bool strict, const frontend::CheckpointKeyOptions& keys,
                  const std::string& json_path) {
  const frontend::RenameRules rules =
      keys.rename.empty() ? frontend::RenameRules{} : frontend::read_rename_rules(keys.rename);
  frontend::Checkpoint c = frontend::read_checkpoint(checkpoint_path, keys.read);
  if (!model && !c.metadata.count("config")) return list_file_keys(c, rules, json_path);

  const frontend::ModelConfig config = frontend::checkpoint_model_config(c, model);
  const frontend::KeyMapReport mapping = frontend::map_to_model_keys(c, config, rules);
  const std::vector<frontend::ExpectedKey> expected = frontend::expected_keys(config, c);
  print_header(c, rules, mapping);

  Counts n;
  const bool renamed = !c.original_keys.empty();
  std::vector<std::string> header{"expected key", "status", "expected", "found"};
  if (renamed) header.push_back("file key");
  Table table(header);
  json rows = json::array();
  std::set<std::string> expected_names;
  for (const frontend::ExpectedKey& e : expected) expected_names.insert(e.key);
  // A missing key's closest unused file key, when comparing every pair is cheap enough.
  std::vector<std::string> candidates;
  for (const auto& entry : c.tensors)
    if (!expected_names.count(entry.first) && !is_ignored_unused(entry.first))
      candidates.push_back(entry.first);
  const auto missing = static_cast<size_t>(
      std::count_if(expected.begin(), expected.end(),
                    [&](const frontend::ExpectedKey& e) { return !c.tensors.count(e.key); }));
  const bool suggest = !candidates.empty() && missing * candidates.size() <= kMaxSuggestionPairs;
  for (const frontend::ExpectedKey& e : expected) {
    const auto found = c.tensors.find(e.key);
    json row{{"key", e.key}, {"expected_shape", e.shape}};
    std::string status, found_text, file_key;
    if (found == c.tensors.end()) {
      status = "missing";
      ++n.missing;
      if (suggest) {
        const std::string closest = frontend::closest_names(e.key, candidates, 1).front();
        found_text = "closest unused: " + closest;
        row["closest_unused"] = closest;
      }
    } else {
      const ir::Tensor& t = found->second;
      file_key = file_key_of(c, e.key);
      found_text = tensor_string(t);
      row["file_key"] = file_key;
      row["dtype"] = ir::dtype_name(t.dtype);
      row["found_shape"] = t.shape;
      if (t.shape != e.shape) {
        status = "shape mismatch";
        ++n.mismatch;
      } else if (!all_finite(t)) {
        status = "non-finite";
        ++n.non_finite;
      } else if (file_key != e.key) {
        status = "renamed";
        ++n.renamed;
      } else {
        status = "matched";
        ++n.matched;
      }
    }
    row["status"] = status;
    std::vector<std::string> cells{e.key, status, ir::shape_string(e.shape), found_text};
    if (renamed) cells.push_back(file_key == e.key ? "" : file_key);
    table.add(std::move(cells));
    rows.push_back(std::move(row));
  }
  fmt::print("\nmodel {}: {} expected keys\n{}", config.name, expected.size(), table.str());

  json unused = json::array();
  Table unused_table({"unused key", "dtype", "shape", "file key", "note"});
  for (const auto& [key, t] : c.tensors) {
    if (expected_names.count(key)) continue;
    const bool ignored = is_ignored_unused(key);
    if (!ignored) ++n.unused;
    const std::string file_key = file_key_of(c, key);
    unused_table.add({key, ir::dtype_name(t.dtype), ir::shape_string(t.shape),
                      file_key == key ? "" : file_key, ignored ? "always ignored" : ""});
    json entry = tensor_json(c, key, t);
    entry["ignored"] = ignored;
    unused.push_back(std::move(entry));
  }
  if (!unused.empty()) fmt::print("\n{}", unused_table.str());

  const bool loads = n.missing == 0 && n.mismatch == 0 && n.non_finite == 0 &&
                     (!strict || n.unused == 0);
  json facts = header_json(c, rules, mapping);
  facts["model"] = config.name;
  facts["keys"] = rows;
  facts["unused"] = unused;
  add_skipped(c, facts);
  facts["counts"] = {{"expected", expected.size()}, {"matched", n.matched},
                     {"renamed", n.renamed},        {"missing", n.missing},
                     {"shape_mismatch", n.mismatch}, {"non_finite", n.non_finite},
                     {"unused", n.unused},          {"skipped", c.skipped.size()}};
  facts["strict"] = strict;
  facts["loads"] = loads;
  fmt::print("\n{} matched, {} renamed, {} missing, {} shape mismatch{}, {} non-finite; {} unused "
             "file key{}{}; {} skipped entr{}\n",
             n.matched, n.renamed, n.missing, n.mismatch, n.mismatch == 1 ? "" : "es",
             n.non_finite, n.unused, n.unused == 1 ? "" : "s",
             n.unused && !strict ? " (a warning; an error under --strict)" : "",
             c.skipped.size(), c.skipped.size() == 1 ? "y" : "ies");
  write_json(json_path, facts);
  if (!loads)
    throw ir::Error(fmt::format(
        "checkpoint '{}' does not load as model {}: {} missing, {} with a wrong shape, {} "
        "non-finite{} (the table above); map its names with --rename or pick the model that "
        "matches it with --model",
        checkpoint_path, config.name, n.missing, n.mismatch, n.non_finite,
        strict ? fmt::format(", {} unused under --strict", n.unused) : ""));
}

}  // namespace tools
