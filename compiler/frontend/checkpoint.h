// Checkpoints: named tensors read from safetensors (and PyTorch .pt) files, and the validating
// accessor model builders take weights through.
#pragma once

#include <map>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "ir/tensor.h"

namespace frontend {

// An entry of a training checkpoint that is not one of the weights (hyper-parameters, optimizer
// state, epoch counters, tensors outside the chosen state_dict): listed, never an error.
struct SkippedEntry {
  std::string key;   // its dotted path in the file ("optimizer_states.0", "epoch")
  std::string what;  // what it holds ("int 12", "dict of 4 entries (2 tensors)", "tensor f32 [8]")
};

struct Checkpoint {
  std::string path;                              // where it was read from, for messages
  std::map<std::string, ir::Tensor> tensors;     // by state_dict key
  std::map<std::string, std::string> metadata;   // safetensors "__metadata__" (string -> string)
  std::string format;                            // "safetensors" or "pt"
  // .pt: the dotted path of the dict the tensors were taken from ("" = the file's top level).
  std::string state_dict_key;
  std::vector<SkippedEntry> skipped;             // in file order
  // Key as the model sees it -> key as the file has it, for every key a prefix strip or a
  // --rename rule changed (load_model; docs/checkpoint-keys.md, "Finding the weights").
  std::map<std::string, std::string> original_keys;
};

// A checkpoint held in memory (made by code, not read): format "memory".
Checkpoint in_memory_checkpoint(std::string name, std::map<std::string, ir::Tensor> tensors,
                                std::map<std::string, std::string> metadata = {});

// How a checkpoint's weights are found in the file.
struct CheckpointOptions {
  // The dotted path of the dict that holds the weights (--state-dict-key), e.g. "state_dict" or
  // "model.ema"; unset: detected (docs/pt-reader.md, "Finding the weights").
  std::optional<std::string> state_dict_key;
  // .pt: globals ("module.name", --allow-global) whose instances are read as inert records that
  // are never called and are listed as skipped, instead of refusing the file
  // (docs/pt-reader.md, "The unpickler runs no code").
  std::vector<std::string> inert_globals;
};

// Reads a safetensors file, validating everything: header length bound, header JSON, dtype
// strings, offsets contiguous and in range, byte size = shape x dtype, data ending at EOF.
// F32, F16, BF16, F64, I8, I32, I64 (and U8) are read and converted to double. Throws ir::Error
// naming the file and what is wrong.
Checkpoint read_safetensors(const std::string& path);

// Writes tensors as safetensors, each stored with its own Tensor::dtype, keys sorted, through a
// temporary file renamed into place. `metadata` goes to "__metadata__".
void write_safetensors(const std::string& path, const std::map<std::string, ir::Tensor>& tensors,
                       const std::map<std::string, std::string>& metadata = {});

// Reads a PyTorch checkpoint written by torch.save (torch >= 1.6, a zip archive) without running
// any of it: a restricted unpickler builds its values, the weights are found (or taken from
// `options.state_dict_key`), nested dicts are flattened with '.', and everything else is listed
// in `skipped` (docs/pt-reader.md). F32, F16, BF16, F64, U8, I8, I32, I64 tensors are read to
// double, views and strided tensors materialised. Throws ir::Error naming the file, the entry and
// the fix.
Checkpoint read_pt(const std::string& path, const CheckpointOptions& options = {});
// The same from the file's bytes in memory, `name` standing for the file in messages.
Checkpoint read_pt_buffer(std::string_view bytes, const std::string& name,
                          const CheckpointOptions& options = {});

// Reads a checkpoint by its extension: .safetensors, or .pt/.pth/.ckpt (read_pt). A safetensors
// file is one flat dict: a `state_dict_key` other than "" is an error for it, and so is an
// `inert_globals` list.
Checkpoint read_checkpoint(const std::string& path, const CheckpointOptions& options = {});

// Hands out a checkpoint's tensors to a model builder, checking each request.
class CheckpointReader {
 public:
  explicit CheckpointReader(const Checkpoint& checkpoint);

  bool has(const std::string& key) const;
  // The tensor `key`, which must have exactly `shape` and only finite values. Errors name the
  // key and the file: a missing key lists the closest existing names; a wrong shape gives the
  // expected and the found shape; a NaN or Inf gives the first bad index.
  const ir::Tensor& take(const std::string& key, const ir::Shape& shape);
  // Keys of the checkpoint that no take() asked for.
  std::vector<std::string> unused_keys() const;
  // Unused keys are an error under `strict` (ir::Error listing them), else a warning line each
  // on `warnings`. Keys ending in "num_batches_tracked" are always ignored.
  void finish(bool strict, std::ostream& warnings) const;

 private:
  const Checkpoint& checkpoint_;
  std::set<std::string> taken_;
};

// The up to `count` keys of `keys` closest to `key` by edit distance, closest first.
std::vector<std::string> closest_names(const std::string& key,
                                       const std::vector<std::string>& keys, size_t count = 5);

}  // namespace frontend
