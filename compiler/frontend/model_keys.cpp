#include "compiler/frontend/model_keys.h"

#include <set>

#include "compiler/frontend/param_source.h"
#include "compiler/frontend/vla_builder.h"

namespace frontend {
namespace {

// Zero tensors of the shapes the builder asks for, recording each request; which keys exist is
// the checkpoint's answer. (The builder only places the tensors in the graph, so their values do
// not change which keys it takes; zeros cost an allocation, random weights seconds for libero.)
class ExpectedKeyRecorder : public ParamSource {
 public:
  explicit ExpectedKeyRecorder(const std::set<std::string>& keys) : keys_(keys) {}

  ir::Tensor take(const std::string& key, const ir::Shape& shape, ParamRole) override {
    if (seen_.insert(key).second) taken_.push_back({key, shape});
    return ir::make_tensor(shape);
  }
  bool has(const std::string& key) const override { return keys_.count(key) != 0; }
  std::vector<ExpectedKey> taken() && { return std::move(taken_); }

 private:
  const std::set<std::string>& keys_;
  std::set<std::string> seen_;
  std::vector<ExpectedKey> taken_;
};

std::vector<ExpectedKey> expected_keys_of(const ModelConfig& config,
                                          const std::set<std::string>& keys) {
  ExpectedKeyRecorder recorder(keys);
  build_model(config, recorder);
  return std::move(recorder).taken();
}

// How many of the expected keys of `config` are among `keys`.
size_t found_expected(const ModelConfig& config, const std::set<std::string>& keys) {
  size_t found = 0;
  for (const ExpectedKey& e : expected_keys_of(config, keys)) found += keys.count(e.key);
  return found;
}

}  // namespace

std::vector<ExpectedKey> expected_keys(const ModelConfig& config, const Checkpoint& checkpoint) {
  std::set<std::string> keys;
  for (const auto& entry : checkpoint.tensors) keys.insert(entry.first);
  return expected_keys_of(config, keys);
}

KeyMapReport map_to_model_keys(Checkpoint& checkpoint, const ModelConfig& config,
                               const RenameRules& rules) {
  std::vector<std::string> keys;
  keys.reserve(checkpoint.tensors.size());
  for (const auto& entry : checkpoint.tensors) keys.push_back(entry.first);
  const std::vector<std::string> prefixes = strippable_prefixes(keys);
  std::string best;
  if (prefixes.size() > 1) {
    size_t best_found = 0;
    for (const std::string& prefix : prefixes) {
      const std::vector<std::string> names = mapped_keys(keys, prefix, rules);
      const size_t found = found_expected(config, {names.begin(), names.end()});
      if (prefix.empty() || found > best_found) {
        best = prefix;
        best_found = found;
      }
    }
  }
  return map_keys(checkpoint, best, rules);
}

}  // namespace frontend
