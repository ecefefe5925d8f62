// A restricted unpickler for the data.pkl of a PyTorch checkpoint (docs/pt-reader.md). It runs
// no code: it builds a tree of values, and the few globals a state dict needs (the allow-list of
// torch.load(weights_only=True)) become values of their own (a dict, a tensor, a dtype) instead
// of being called. Any other global is refused where it is loaded, unless the caller names it as
// inert: its instances are then records that are never called.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace frontend::pickle {

enum class Kind {
  none,
  boolean,      // integer: 0 or 1
  integer,      // integer
  big_integer,  // a LONG wider than 64 bits; integer: its byte count
  floating,     // floating
  string,       // text (UTF-8)
  bytes,        // text (raw bytes)
  tuple,        // items
  list,         // items
  set,          // items
  dict,         // items: key0, value0, key1, value1, ... in insertion order
  global,       // text: "module.name"; role: what it stands for
  storage,      // storage: a persistent id naming data/<key>
  tensor,       // tensor: a view into a storage
  dtype,        // text: "float32"
  device,       // text: "cpu", "cuda:0"
  // An instance of an inert global: text: its name; items: its arguments, then whatever the
  // pickle adds to it (its state; its items when it subclasses dict or list).
  record,
};

// What an allowed global stands for.
enum class Role {
  ordered_dict,        // collections.OrderedDict
  rebuild_tensor,      // torch._utils._rebuild_tensor_v2
  rebuild_parameter,   // torch._utils._rebuild_parameter(_with_state)
  storage_type,        // torch.FloatStorage, ...: text of the Value: the type's name
  dtype,               // torch.float32, ...
  device,              // torch.device
  size,                // torch.Size
  codecs_encode,       // _codecs.encode (protocol 2's way of writing bytes)
  set,                 // builtins.set, builtins.frozenset
  inert,               // named by the caller: instances become records
};

struct Value;

// data/<key> of the archive, holding `numel` elements of the storage type `type`.
struct StorageRef {
  std::string type;  // "FloatStorage"
  std::string key;
  int64_t numel = 0;
};

// torch._utils._rebuild_tensor_v2(storage, storage_offset, size, stride, ...): a strided view.
struct TensorRef {
  const Value* storage = nullptr;  // Kind::storage
  int64_t offset = 0;              // in elements
  std::vector<int64_t> sizes;
  std::vector<int64_t> strides;    // in elements, each >= 0
};

struct Value {
  Kind kind = Kind::none;
  Role role = Role::inert;  // Kind::global
  int64_t integer = 0;
  double floating = 0;
  std::string text;
  std::vector<Value*> items;
  std::unique_ptr<StorageRef> storage;
  std::unique_ptr<TensorRef> tensor;
};

// Bounds of one unpickling: a pickle beyond them is refused naming the bound.
struct Limits {
  size_t max_stack = size_t{1} << 17;   // values on the stack (SETITEMS batches 1000 pairs)
  size_t max_marks = 4096;              // open MARKs: nesting of containers being built
  size_t max_values = size_t{1} << 22;  // values created
  uint64_t max_memo_index = uint64_t{1} << 22;
};

// The value tree of one pickle. Values are owned by `arena` and point at each other without
// ownership, so a pickle whose memo makes a list contain itself needs no cycle-aware cleanup.
struct Unpickled {
  std::vector<std::unique_ptr<Value>> arena;
  const Value* root = nullptr;
};

// Unpickles `size` bytes. `inert_globals` ("module.name") are read as inert records. Errors are
// ir::Error, their message starting with `where` (the file and the entry) and naming the byte
// offset, the opcode and, for a refused global, the key path being built and the fix.
Unpickled unpickle(const unsigned char* data, size_t size,
                   const std::vector<std::string>& inert_globals, const std::string& where,
                   const Limits& limits = {});

// The globals the machine reads as values, "module.name", for messages and docs.
std::vector<std::string> allowed_global_names();

}  // namespace frontend::pickle
