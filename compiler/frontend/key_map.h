// Renaming a checkpoint's keys to the model's: a common prefix stripped (module., model.,
// _orig_mod.), then the ordered rules of a --rename file (docs/checkpoint-keys.md, "Renaming
// keys").
#pragma once

#include <regex>
#include <string>
#include <vector>

#include "compiler/frontend/checkpoint.h"

namespace frontend {

// One line `REGEX -> REPLACEMENT` of a rules file.
struct RenameRule {
  std::string where;        // "FILE:LINE", for messages
  std::string pattern;      // the REGEX as written
  std::regex regex;         // ECMAScript
  std::string replacement;  // ECMAScript format: $1.. groups, $& the match
};

struct RenameRules {
  std::string path;  // the file they came from ("" when there are none)
  std::vector<RenameRule> rules;
};

// Parses rules from `text`; `name` is the file named in messages. One rule a line, `REGEX ->
// REPLACEMENT` split at the first "->", both sides trimmed (the replacement may be empty); lines
// whose first non-blank character is '#', and blank lines, are skipped. A line without "->", an
// empty REGEX or a REGEX std::regex refuses is an ir::Error naming the file and line.
RenameRules parse_rename_rules(const std::string& text, const std::string& name);
// Reads and parses the rules file `path`.
RenameRules read_rename_rules(const std::string& path);

// `key` rewritten by the first rule whose REGEX matches somewhere in it: every match of that
// REGEX in the key is replaced (as Python's re.sub does); the later rules are not tried. A key
// no rule matches is returned as it is. `*rule` is set to the index of the rule used (or -1).
std::string rename_key(const RenameRules& rules, const std::string& key, int* rule = nullptr);

// The prefixes whose stripping prefix detection considers for `keys`: "" first, then each
// longer run of module., model. and _orig_mod. that every key starts with ("module.",
// "module.model.", ...). Only "" when the keys share none of them (or there are no keys).
std::vector<std::string> strippable_prefixes(const std::vector<std::string>& keys);

// The names `keys` get when `prefix` is stripped and then `rules` applied, in the same order.
std::vector<std::string> mapped_keys(const std::vector<std::string>& keys,
                                     const std::string& prefix, const RenameRules& rules);

// What map_keys did.
struct KeyMapReport {
  std::string prefix;                 // stripped from every key ("" none)
  std::vector<int64_t> rule_matches;  // per rule: how many keys it renamed
};

// Renames `checkpoint`'s tensors: `prefix` (which every key must start with) stripped, then
// `rules`. Every key that changes is recorded in original_keys (model key -> file key). Two file
// keys given one name, or a key renamed to "", are an ir::Error naming both keys and the rule.
KeyMapReport map_keys(Checkpoint& checkpoint, const std::string& prefix,
                      const RenameRules& rules);

}  // namespace frontend
