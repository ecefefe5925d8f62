// g++ 12 reports -Wmaybe-uninitialized falsely inside libstdc++'s regex compiler
// (std::__detail::_Compiler) at -O2 with the sanitizers; the state it names is initialised.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include "compiler/frontend/key_map.h"

#include <fmt/format.h>

#include <array>
#include <fstream>
#include <sstream>
#include <utility>

#include "ir/error.h"

namespace frontend {
namespace {

// The prefixes training wrappers put before every key: DistributedDataParallel and
// DataParallel (module.), Lightning modules and EMA wrappers holding the net as `model`
// (model.), torch.compile (_orig_mod.).
constexpr std::array<const char*, 3> kWrapperPrefixes{"module.", "model.", "_orig_mod."};

std::string trimmed(const std::string& s) {
  const size_t begin = s.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const size_t end = s.find_last_not_of(" \t\r");
  return s.substr(begin, end - begin + 1);
}

const char* const kRuleForm = "each rule is one line 'REGEX -> REPLACEMENT' (e.g. "
                              "'^encoder\\.(.*) -> sve.$1'); '#' starts a comment line";

}  // namespace

RenameRules parse_rename_rules(const std::string& text, const std::string& name) {
  RenameRules rules;
  rules.path = name;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string content = trimmed(line);
    if (content.empty() || content[0] == '#') continue;
    const std::string where = fmt::format("{}:{}", name, number);
    const size_t arrow = content.find("->");
    if (arrow == std::string::npos)
      throw ir::Error("rename rules " + where + ": '" + content + "' has no '->'; " + kRuleForm);
    RenameRule rule;
    rule.where = where;
    rule.pattern = trimmed(content.substr(0, arrow));
    rule.replacement = trimmed(content.substr(arrow + 2));
    if (rule.pattern.empty())
      throw ir::Error("rename rules " + where + ": the rule has no REGEX before '->'; " +
                      kRuleForm);
    try {
      rule.regex = std::regex(rule.pattern, std::regex::ECMAScript);
    } catch (const std::regex_error& e) {
      throw ir::Error("rename rules " + where + ": bad regular expression '" + rule.pattern +
                      "' (" + e.what() + "); write it in ECMAScript syntax, escaping '.' as "
                      "'\\.' where a dot is meant");
    }
    rules.rules.push_back(std::move(rule));
  }
  return rules;
}

RenameRules read_rename_rules(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw ir::Error("cannot read the rename rules '" + path + "': no such readable file; give "
                    "--rename a text file of rules 'REGEX -> REPLACEMENT'");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_rename_rules(text.str(), path);
}

std::string rename_key(const RenameRules& rules, const std::string& key, int* rule) {
  if (rule) *rule = -1;
  for (size_t i = 0; i < rules.rules.size(); ++i) {
    const RenameRule& r = rules.rules[i];
    if (!std::regex_search(key, r.regex)) continue;
    if (rule) *rule = static_cast<int>(i);
    return std::regex_replace(key, r.regex, r.replacement);
  }
  return key;
}

std::vector<std::string> strippable_prefixes(const std::vector<std::string>& keys) {
  std::vector<std::string> prefixes{""};
  if (keys.empty()) return prefixes;
  for (bool longer = true; longer;) {
    longer = false;
    for (const char* wrapper : kWrapperPrefixes) {
      const std::string candidate = prefixes.back() + wrapper;
      bool all = true;
      for (const std::string& key : keys)
        // A key that is the prefix itself and nothing more would be stripped to "".
        if (key.size() <= candidate.size() || !key.starts_with(candidate)) {
          all = false;
          break;
        }
      if (all) {
        prefixes.push_back(candidate);
        longer = true;
        break;
      }
    }
  }
  return prefixes;
}

std::vector<std::string> mapped_keys(const std::vector<std::string>& keys,
                                     const std::string& prefix, const RenameRules& rules) {
  std::vector<std::string> names;
  names.reserve(keys.size());
  for (const std::string& key : keys) names.push_back(rename_key(rules, key.substr(prefix.size())));
  return names;
}

KeyMapReport map_keys(Checkpoint& checkpoint, const std::string& prefix,
                      const RenameRules& rules) {
  KeyMapReport report;
  report.prefix = prefix;
  report.rule_matches.assign(rules.rules.size(), 0);
  if (prefix.empty() && rules.rules.empty()) return report;
  std::map<std::string, ir::Tensor> renamed;
  std::map<std::string, std::string> original;  // new name -> file key
  std::map<std::string, int> by_rule;          // new name -> the rule that made it (-1: none)
  for (auto& [key, tensor] : checkpoint.tensors) {
    if (!key.starts_with(prefix))
      throw ir::Error("checkpoint '" + checkpoint.path + "': key '" + key +
                      "' does not start with the prefix '" + prefix + "' being stripped");
    const auto known = checkpoint.original_keys.find(key);
    const std::string file_key = known == checkpoint.original_keys.end() ? key : known->second;
    int rule = -1;
    const std::string name = rename_key(rules, key.substr(prefix.size()), &rule);
    const std::string by =
        rule >= 0 ? " by the rule " + rules.rules[static_cast<size_t>(rule)].where + " ('" +
                        rules.rules[static_cast<size_t>(rule)].pattern + "')"
                  : "";
    if (name.empty())
      throw ir::Error("checkpoint '" + checkpoint.path + "': key '" + file_key +
                      "' is renamed to the empty name" + by + "; make the rule keep a name");
    if (auto [it, inserted] = original.emplace(name, file_key); !inserted) {
      const int other = by_rule[name];
      const std::string other_by =
          other >= 0 ? " by the rule " + rules.rules[static_cast<size_t>(other)].where : "";
      throw ir::Error("checkpoint '" + checkpoint.path + "': the keys '" + it->second + "'" +
                      other_by + " and '" + file_key + "'" + by + " are both renamed to '" +
                      name + "'; change the rules so that every key gets its own name");
    }
    by_rule[name] = rule;
    if (rule >= 0) ++report.rule_matches[static_cast<size_t>(rule)];
    renamed.emplace(name, std::move(tensor));
  }
  checkpoint.tensors = std::move(renamed);
  std::map<std::string, std::string> original_keys;
  for (const auto& [name, file_key] : original)
    if (name != file_key) original_keys.emplace(name, file_key);
  checkpoint.original_keys = std::move(original_keys);
  return report;
}

}  // namespace frontend
