// Choosing a checkpoint reader by file extension, and handing a checkpoint's tensors to a model
// builder with checks whose errors tell the user which name, shape or value is wrong.
#include "compiler/frontend/checkpoint.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <utility>

#include "compiler/frontend/pt_checkpoint.h"
#include "compiler/frontend/pt_zip.h"
#include "ir/error.h"

namespace frontend {
namespace {

const char* const kMatchModelHint = "check that the checkpoint matches --model";

bool is_ignored_unused(const std::string& key) {
  static const std::string suffix = "num_batches_tracked";  // BN bookkeeping, never a weight
  return key.size() >= suffix.size() &&
         key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Levenshtein distance (insert, delete, substitute each cost 1), two rows at a time.
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> previous(b.size() + 1), current(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) previous[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t substitute = previous[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, substitute});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

std::string quoted_list(const std::vector<std::string>& names, size_t limit) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < limit; ++i) {
    if (i) s += ", ";
    s += "'" + names[i] + "'";
  }
  if (names.size() > limit) s += fmt::format(" and {} more", names.size() - limit);
  return s;
}

}  // namespace

Checkpoint in_memory_checkpoint(std::string name, std::map<std::string, ir::Tensor> tensors,
                                std::map<std::string, std::string> metadata) {
  Checkpoint checkpoint;
  checkpoint.path = std::move(name);
  checkpoint.tensors = std::move(tensors);
  checkpoint.metadata = std::move(metadata);
  checkpoint.format = "memory";
  return checkpoint;
}

Checkpoint read_pt(const std::string& path, const CheckpointOptions& options) {
  PtArchive archive = PtArchive::open_file(path);
  return read_pt_archive(archive, options);
}

Checkpoint read_pt_buffer(std::string_view bytes, const std::string& name,
                          const CheckpointOptions& options) {
  PtArchive archive = PtArchive::open_buffer(bytes, name);
  return read_pt_archive(archive, options);
}

Checkpoint read_checkpoint(const std::string& path, const CheckpointOptions& options) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (extension == ".safetensors") {
    if (options.state_dict_key && !options.state_dict_key->empty())
      throw ir::Error("cannot read checkpoint '" + path + "' with --state-dict-key '" +
                      *options.state_dict_key +
                      "': a safetensors file is one flat dict of tensors; drop --state-dict-key");
    if (!options.inert_globals.empty())
      throw ir::Error("cannot read checkpoint '" + path + "' with --allow-global '" +
                      options.inert_globals.front() +
                      "': a safetensors file holds no Python objects; drop --allow-global");
    return read_safetensors(path);
  }
  // Lightning's .ckpt is a torch.save archive too.
  if (extension == ".pt" || extension == ".pth" || extension == ".ckpt") return read_pt(path, options);
  throw ir::Error("cannot read checkpoint '" + path + "': " +
                  (extension.empty() ? std::string("it has no file extension")
                                     : "unknown extension '" + extension + "'") +
                  "; supported extensions: .safetensors, .pt, .pth, .ckpt");
}

CheckpointReader::CheckpointReader(const Checkpoint& checkpoint) : checkpoint_(checkpoint) {}

bool CheckpointReader::has(const std::string& key) const {
  return checkpoint_.tensors.count(key) != 0;
}

const ir::Tensor& CheckpointReader::take(const std::string& key, const ir::Shape& shape) {
  const auto found = checkpoint_.tensors.find(key);
  if (found == checkpoint_.tensors.end()) {
    std::vector<std::string> keys;
    keys.reserve(checkpoint_.tensors.size());
    for (const auto& entry : checkpoint_.tensors) keys.push_back(entry.first);
    const std::string closest =
        keys.empty() ? std::string("the checkpoint holds no tensors at all")
                     : "closest names in it: " + quoted_list(closest_names(key, keys), 5);
    throw ir::Error("checkpoint '" + checkpoint_.path + "' has no tensor '" + key + "' (" +
                    closest + "); " + kMatchModelHint + " and was exported with the same "
                    "parameter names, or map its names with --rename (`neurotile inspect CHECKPOINT "
                    "--keys` lists every key the model expects)");
  }
  const ir::Tensor& tensor = found->second;
  const auto renamed = checkpoint_.original_keys.find(key);
  const std::string from = renamed == checkpoint_.original_keys.end()
                               ? std::string()
                               : " (the file's '" + renamed->second + "')";
  if (tensor.shape != shape)
    throw ir::Error("tensor '" + key + "'" + from + " in checkpoint '" + checkpoint_.path +
                    "': expected " +
                    ir::shape_string(shape) + ", found " + ir::shape_string(tensor.shape) + "; " +
                    kMatchModelHint + " (a different model size or configuration)");
  for (size_t i = 0; i < tensor.data.size(); ++i)
    if (!std::isfinite(tensor.data[i]))
      throw ir::Error(fmt::format(
          "tensor '{}'{} in checkpoint '{}' has the non-finite value {} at flat index {} (of "
          "{}); the checkpoint is damaged or its training diverged - export it again from a "
          "model with finite weights",
          key, from, checkpoint_.path, tensor.data[i], i, tensor.data.size()));
  taken_.insert(key);
  return tensor;
}

std::vector<std::string> CheckpointReader::unused_keys() const {
  std::vector<std::string> unused;
  for (const auto& entry : checkpoint_.tensors)
    if (!taken_.count(entry.first)) unused.push_back(entry.first);
  return unused;
}

void CheckpointReader::finish(bool strict, std::ostream& warnings) const {
  std::vector<std::string> unused;
  for (std::string& key : unused_keys())
    if (!is_ignored_unused(key)) unused.push_back(std::move(key));
  if (unused.empty()) return;
  if (strict)
    throw ir::Error(fmt::format(
        "checkpoint '{}' has {} tensor{} the model does not use: {}; {}, or pass --strict=false "
        "to load it anyway",
        checkpoint_.path, unused.size(), unused.size() == 1 ? "" : "s", quoted_list(unused, 20),
        kMatchModelHint));
  for (const std::string& key : unused)
    warnings << "warning: checkpoint '" << checkpoint_.path << "': tensor '" << key
             << "' is not used by the model (ignored because --strict=false)\n";
}

std::vector<std::string> closest_names(const std::string& key, const std::vector<std::string>& keys,
                                       size_t count) {
  std::vector<std::pair<size_t, std::string>> ranked;
  ranked.reserve(keys.size());
  for (const std::string& k : keys) ranked.emplace_back(edit_distance(key, k), k);
  // Ties go to the alphabetically first name, so the list does not depend on the input order.
  const size_t n = std::min(count, ranked.size());
  std::partial_sort(ranked.begin(), ranked.begin() + static_cast<std::ptrdiff_t>(n), ranked.end());
  std::vector<std::string> names;
  names.reserve(n);
  for (size_t i = 0; i < n; ++i) names.push_back(std::move(ranked[i].second));
  return names;
}

}  // namespace frontend
