// From the value tree of a PyTorch checkpoint to its tensors. Walking the tree is recursive but
// bounded: at most kMaxNesting levels (a cyclic or absurdly deep pickle is refused) and at most
// kMaxVisits values visited in all (a tree whose memo shares one list many times over is refused
// rather than walked for ever).
#include "compiler/frontend/pt_checkpoint.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "compiler/frontend/pickle_machine.h"
#include "compiler/frontend/safetensors_element_codec.h"
#include "ir/error.h"

namespace frontend {
namespace {

using pickle::Kind;
using pickle::Value;

constexpr uint64_t kMaxPickleBytes = uint64_t{1} << 30;
constexpr int kMaxNesting = 64;
constexpr uint64_t kMaxVisits = uint64_t{1} << 22;
// The tensors' elements together: at most this many per byte of the file, plus kElementsSlack;
// more can only come from views that repeat their storage's elements (stride 0, overlaps).
constexpr uint64_t kElementsPerFileByte = 4;
constexpr uint64_t kElementsSlack = uint64_t{1} << 20;

const char* const kPickHint =
    "name the dict that holds the weights with --state-dict-key (a dotted path; digits index "
    "lists)";

struct StorageType {
  const char* name;  // torch's storage class
  const char* dtype;  // as neurotile or torch names it
  int64_t bytes;
  std::optional<ir::DType> read_as;  // nothing: not read by neurotile
};

constexpr StorageType kStorageTypes[] = {
    {"FloatStorage", "f32", 4, ir::DType::f32},
    {"DoubleStorage", "f64", 8, ir::DType::f64},
    {"HalfStorage", "f16", 2, ir::DType::f16},
    {"BFloat16Storage", "bf16", 2, ir::DType::bf16},
    {"ByteStorage", "u8", 1, ir::DType::u8},
    {"CharStorage", "i8", 1, ir::DType::i8},
    {"IntStorage", "i32", 4, ir::DType::i32},
    {"LongStorage", "i64", 8, ir::DType::i64},
    {"ShortStorage", "i16", 2, std::nullopt},
    {"BoolStorage", "bool", 1, std::nullopt},
    {"ComplexHalfStorage", "complex32", 4, std::nullopt},
    {"ComplexFloatStorage", "complex64", 8, std::nullopt},
    {"ComplexDoubleStorage", "complex128", 16, std::nullopt},
    {"QInt8Storage", "qint8", 1, std::nullopt},
    {"QUInt8Storage", "quint8", 1, std::nullopt},
    {"QInt32Storage", "qint32", 4, std::nullopt},
    {"QUInt4x2Storage", "quint4x2", 1, std::nullopt},
    {"QUInt2x4Storage", "quint2x4", 1, std::nullopt},
};

const StorageType& storage_type(const Value& tensor) {
  const std::string& name = tensor.tensor->storage->storage->type;
  for (const StorageType& t : kStorageTypes)
    if (name == t.name) return t;
  return kStorageTypes[4];  // unreachable: the machine admits only the names above
}

std::string key_text(const Value& key) {
  if (key.kind == Kind::string) return key.text;
  if (key.kind == Kind::integer) return std::to_string(key.integer);
  return "<" + std::string(key.kind == Kind::tuple ? "tuple" : "key") + ">";
}

std::string join(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

std::string quoted(const std::vector<std::string>& names, size_t limit) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < limit; ++i) s += (i ? ", '" : "'") + names[i] + "'";
  if (names.size() > limit) s += fmt::format(" and {} more", names.size() - limit);
  return s.empty() ? "none" : s;
}

bool holds_tensor_directly(const Value& dict) {
  for (size_t i = 1; i < dict.items.size(); i += 2)
    if (dict.items[i]->kind == Kind::tensor) return true;
  return false;
}

class TreeReader {
 public:
  TreeReader(PtArchive& archive, const CheckpointOptions& options)
      : archive_(archive), options_(options) {}

  Checkpoint read() {
    check_byte_order();
    const std::vector<unsigned char> pickle_bytes = archive_.read("data.pkl", kMaxPickleBytes);
    const pickle::Unpickled tree =
        pickle::unpickle(pickle_bytes.data(), pickle_bytes.size(), options_.inert_globals,
                         archive_.where("data.pkl"));
    const Value& root = *tree.root;
    if (root.kind != Kind::dict)
      throw ir::Error(archive_.where() + ": its top level is " + describe(root, 0) +
                      ", not a dict of named tensors; " +
                      "save it with torch.save(model.state_dict(), path)");
    checkpoint_.path = archive_.name();
    checkpoint_.format = "pt";
    const Value& weights = options_.state_dict_key ? named(root, *options_.state_dict_key)
                                                   : detected(root);
    flatten(weights, "", 1);
    materialise();
    return std::move(checkpoint_);
  }

 private:
  void visit() {
    if (++visits_ > kMaxVisits)
      throw ir::Error(fmt::format("{}: walking its values would visit more than {} of them (the "
                                  "pickle shares values many times over: damaged or hostile)",
                                  archive_.where("data.pkl"), kMaxVisits));
  }
  void check_depth(int depth, const std::string& where) const {
    if (depth > kMaxNesting)
      throw ir::Error(fmt::format("{}: its values nest deeper than {} levels at '{}' (a value "
                                  "that contains itself, or a damaged or hostile pickle)",
                                  archive_.where("data.pkl"), kMaxNesting,
                                  where.size() <= 60 ? where : where.substr(0, 57) + "..."));
  }

  void check_byte_order() {
    const std::optional<uint64_t> size = archive_.entry_size("byteorder");
    if (!size) return;  // torch < 1.10 wrote none, and only little-endian
    const std::vector<unsigned char> bytes = archive_.read("byteorder", 16);
    std::string order(bytes.begin(), bytes.end());
    while (!order.empty() && std::isspace(static_cast<unsigned char>(order.back()))) order.pop_back();
    if (order == "little") return;
    if (order == "big")
      throw ir::Error(archive_.where("byteorder") +
                      ": the checkpoint was saved on a big-endian machine, whose storages "
                      "neurotile does not read; load and save it again on a little-endian one");
    throw ir::Error(archive_.where("byteorder") + ": it says '" + order.substr(0, 32) +
                    "', expected 'little'; the file is damaged");
  }

  int tensor_count(const Value& v, int depth, const std::string& where) {
    visit();
    check_depth(depth, where);
    if (v.kind == Kind::tensor) return 1;
    int count = 0;
    if (v.kind == Kind::dict) {
      for (size_t i = 1; i < v.items.size(); i += 2)
        count += tensor_count(*v.items[i], depth + 1, join(where, key_text(*v.items[i - 1])));
    } else if (v.kind == Kind::list || v.kind == Kind::tuple || v.kind == Kind::set ||
               v.kind == Kind::record) {
      for (size_t i = 0; i < v.items.size(); ++i)
        count += tensor_count(*v.items[i], depth + 1, join(where, std::to_string(i)));
    }
    return count;
  }

  // What a skipped entry holds, in a few words.
  std::string describe(const Value& v, int depth, const std::string& where = "") {
    const auto with_tensors = [&](std::string s) {
      const int tensors = tensor_count(v, depth, where);
      if (tensors) s += fmt::format(" ({} tensor{})", tensors, tensors == 1 ? "" : "s");
      return s;
    };
    switch (v.kind) {
      case Kind::none: return "None";
      case Kind::boolean: return v.integer ? "bool True" : "bool False";
      case Kind::integer: return fmt::format("int {}", v.integer);
      case Kind::big_integer: return fmt::format("int of {} bytes", v.integer);
      case Kind::floating: return fmt::format("float {}", v.floating);
      case Kind::string:
        return v.text.size() <= 40 ? "string '" + v.text + "'"
                                   : "string '" + v.text.substr(0, 37) + "...'";
      case Kind::bytes: return fmt::format("bytes ({})", v.text.size());
      case Kind::tuple:
      case Kind::list:
      case Kind::set:
        return with_tensors(fmt::format("{} of {} item{}",
                                        v.kind == Kind::tuple ? "tuple"
                                        : v.kind == Kind::list ? "list" : "set",
                                        v.items.size(), v.items.size() == 1 ? "" : "s"));
      case Kind::dict:
        return with_tensors(fmt::format("dict of {} entr{}", v.items.size() / 2,
                                        v.items.size() == 2 ? "y" : "ies"));
      case Kind::tensor:
        return fmt::format("tensor {} {}", storage_type(v).dtype,
                           ir::shape_string(v.tensor->sizes));
      case Kind::dtype: return "dtype torch." + v.text;
      case Kind::device: return "device " + v.text;
      case Kind::record: return with_tensors(v.text + " record (inert, never called)");
      case Kind::storage: return "storage data/" + v.storage->key;
      case Kind::global: return "global " + v.text;
    }
    return "value";
  }

  void skip(const std::string& key, const Value& v, int depth) {
    checkpoint_.skipped.push_back({key, describe(v, depth, key)});
  }

  // Every entry of `dict` but `keep` is skipped, under `prefix`.
  void skip_siblings(const Value& container, const Value* keep, const std::string& prefix,
                     int depth) {
    if (container.kind == Kind::dict) {
      for (size_t i = 1; i < container.items.size(); i += 2)
        if (container.items[i] != keep)
          skip(join(prefix, key_text(*container.items[i - 1])), *container.items[i], depth);
    } else {
      for (size_t i = 0; i < container.items.size(); ++i)
        if (container.items[i] != keep)
          skip(join(prefix, std::to_string(i)), *container.items[i], depth);
    }
  }

  const Value& named(const Value& root, const std::string& path) {
    checkpoint_.state_dict_key = path;
    const Value* at = &root;
    std::string walked;
    size_t begin = 0;
    int depth = 1;
    while (!path.empty() && begin <= path.size()) {
      const size_t dot = std::min(path.find('.', begin), path.size());
      const std::string part = path.substr(begin, dot - begin);
      begin = dot + 1;
      const Value* next = nullptr;
      std::vector<std::string> available;
      if (at->kind == Kind::dict) {
        for (size_t i = 0; i + 1 < at->items.size(); i += 2) {
          available.push_back(key_text(*at->items[i]));
          if (!next && available.back() == part) next = at->items[i + 1];
        }
      } else if (at->kind == Kind::list || at->kind == Kind::tuple) {
        const bool digits = !part.empty() && part.size() < 10 &&
                            std::all_of(part.begin(), part.end(),
                                        [](char c) { return std::isdigit(static_cast<unsigned char>(c)); });
        if (digits && std::stoul(part) < at->items.size()) next = at->items[std::stoul(part)];
        available.push_back(fmt::format("0 to {}", static_cast<int64_t>(at->items.size()) - 1));
      }
      if (!next)
        throw ir::Error(fmt::format(
            "{}: --state-dict-key '{}': {} has no entry '{}' (it is {}; its entries: {}); {}",
            archive_.where(), path, walked.empty() ? "the top level" : "'" + walked + "'", part,
            describe(*at, depth), quoted(available, 12), tensor_dicts_hint(root)));
      skip_siblings(*at, next, walked, depth);
      walked = join(walked, part);
      at = next;
      ++depth;
    }
    if (at->kind != Kind::dict)
      throw ir::Error(fmt::format("{}: --state-dict-key '{}' names {}, not a dict of tensors; {}",
                                  archive_.where(), path, describe(*at, depth),
                                  tensor_dicts_hint(root)));
    return *at;
  }

  // What a wrong --state-dict-key could have named instead, with kPickHint.
  std::string tensor_dicts_hint(const Value& root) {
    std::vector<std::string> holders;
    find_tensor_dicts(root, "", 1, holders);
    if (holders.empty()) return "the file holds no tensors at all - it is not a checkpoint of weights";
    return "the dicts that hold tensors: " + quoted(holders, 12) + "; " + kPickHint;
  }

  const Value& detected(const Value& root) {
    if (holds_tensor_directly(root)) return root;
    for (const std::string& name : state_dict_candidates())
      for (size_t i = 0; i + 1 < root.items.size(); i += 2) {
        const Value& value = *root.items[i + 1];
        if (key_text(*root.items[i]) == name && value.kind == Kind::dict &&
            tensor_count(value, 1, name) > 0) {
          checkpoint_.state_dict_key = name;
          skip_siblings(root, &value, "", 1);
          return value;
        }
      }
    std::vector<std::string> holders;
    find_tensor_dicts(root, "", 1, holders);
    std::string candidates;
    for (const std::string& c : state_dict_candidates()) candidates += ", " + c;
    throw ir::Error(fmt::format(
        "{}: no dict of tensors where the weights are looked for (the top level{}); {}",
        archive_.where(), candidates,
        holders.empty() ? std::string("it holds no tensors at all - it is not a checkpoint of "
                                      "weights")
                        : "the dicts that hold tensors: " + quoted(holders, 12) + "; " + kPickHint));
  }

  void find_tensor_dicts(const Value& v, const std::string& where, int depth,
                         std::vector<std::string>& out) {
    visit();
    check_depth(depth, where);
    if (v.kind == Kind::dict) {
      if (holds_tensor_directly(v)) out.push_back(where.empty() ? "(top level)" : where);
      for (size_t i = 1; i < v.items.size(); i += 2)
        find_tensor_dicts(*v.items[i], join(where, key_text(*v.items[i - 1])), depth + 1, out);
    } else if (v.kind == Kind::list || v.kind == Kind::tuple) {
      for (size_t i = 0; i < v.items.size(); ++i)
        find_tensor_dicts(*v.items[i], join(where, std::to_string(i)), depth + 1, out);
    }
  }

  void flatten(const Value& dict, const std::string& prefix, int depth) {
    visit();
    check_depth(depth, prefix);
    for (size_t i = 0; i + 1 < dict.items.size(); i += 2) {
      const std::string key = join(prefix, key_text(*dict.items[i]));
      const Value& value = *dict.items[i + 1];
      if (value.kind == Kind::dict && !value.items.empty()) {
        flatten(value, key, depth + 1);
      } else if (value.kind == Kind::tensor && storage_type(value).read_as) {
        if (!pending_keys_.insert(key).second)
          throw ir::Error(archive_.where("data.pkl") + ": the tensor '" + key +
                          "' appears twice in the state dict; the file is damaged");
        pending_.push_back({key, &value});
      } else if (value.kind == Kind::tensor) {
        checkpoint_.skipped.push_back(
            {key, describe(value, depth) + " (dtype " + storage_type(value).dtype +
                      " is not read by neurotile: convert it to a float type before saving)"});
      } else {
        skip(key, value, depth);
      }
    }
  }

  struct Pending {
    std::string key;
    const Value* tensor;
  };

  // Reads each storage once, for all the tensors that view it, then lets it go.
  void materialise() {
    std::map<std::string, std::vector<const Pending*>> by_storage;
    for (const Pending& p : pending_) by_storage[p.tensor->tensor->storage->storage->key].push_back(&p);
    uint64_t element_limit = 0;
    if (__builtin_mul_overflow(kElementsPerFileByte, archive_.file_bytes(), &element_limit) ||
        __builtin_add_overflow(element_limit, kElementsSlack, &element_limit))
      element_limit = UINT64_MAX;
    uint64_t elements = 0;
    for (const auto& [storage_key, tensors] : by_storage) {
      const std::string entry = "data/" + storage_key;
      if (storage_key.empty() || storage_key.size() > 64 ||
          !std::all_of(storage_key.begin(), storage_key.end(),
                       [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }))
        throw ir::Error(archive_.where("data.pkl") + ": the storage key '" +
                        storage_key.substr(0, 64) + "' is not one torch.save writes (a short "
                        "name of letters and digits); the file is damaged");
      const std::optional<uint64_t> entry_bytes = archive_.entry_size(entry);
      if (!entry_bytes)
        throw ir::Error(archive_.where(entry) + ": tensor '" + tensors.front()->key +
                        "' views this storage, but the archive has no such entry; the file is "
                        "damaged or truncated");
      for (const Pending* p : tensors) check_view(*p, *entry_bytes, entry);
      for (const Pending* p : tensors) {
        const uint64_t n = static_cast<uint64_t>(ir::numel(p->tensor->tensor->sizes));
        if (n > element_limit - elements)
          throw ir::Error(fmt::format(
              "{}: tensor '{}' would bring the elements read to more than {} ({} per byte of "
              "the file, plus {}): its views repeat their storages' elements beyond what a "
              "checkpoint needs; save it with .contiguous() tensors",
              archive_.where(entry), p->key, element_limit, kElementsPerFileByte,
              kElementsSlack));
        elements += n;
      }
      const std::vector<unsigned char> bytes = archive_.read(entry, *entry_bytes);
      for (const Pending* p : tensors) convert(*p, bytes, entry);
    }
  }

  // The storage holds exactly what its persistent id declares, and the view lies inside it.
  void check_view(const Pending& p, uint64_t entry_bytes, const std::string& entry) {
    const pickle::TensorRef& ref = *p.tensor->tensor;
    const StorageType& type = storage_type(*p.tensor);
    const int64_t storage_numel = ref.storage->storage->numel;
    uint64_t declared = 0;
    if (__builtin_mul_overflow(static_cast<uint64_t>(storage_numel),
                               static_cast<uint64_t>(type.bytes), &declared) ||
        declared != entry_bytes)
      throw ir::Error(fmt::format(
          "{}: tensor '{}': its storage declares {} elements of {} ({} bytes each), but the "
          "entry holds {} bytes; the file is damaged or truncated",
          archive_.where(entry), p.key, storage_numel, type.dtype, type.bytes, entry_bytes));
    // numel and the largest element index, checked for overflow: a forged size must not wrap.
    int64_t numel = 1;
    int64_t last = ref.offset;
    bool overflow = false;
    for (size_t d = 0; d < ref.sizes.size(); ++d) {
      int64_t span = 0;
      overflow |= __builtin_mul_overflow(numel, ref.sizes[d], &numel);
      if (ref.sizes[d] > 0) {
        overflow |= __builtin_mul_overflow(ref.sizes[d] - 1, ref.strides[d], &span);
        overflow |= __builtin_add_overflow(last, span, &last);
      }
    }
    const std::string view = fmt::format("size {}, stride {}, offset {}",
                                         ir::shape_string(ref.sizes),
                                         ir::shape_string(ref.strides), ref.offset);
    if (overflow)
      throw ir::Error(fmt::format("{}: tensor '{}' ({}) is too large; the file is damaged",
                                  archive_.where(entry), p.key, view));
    if (numel == 0 ? ref.offset > storage_numel : last >= storage_numel)
      throw ir::Error(fmt::format(
          "{}: tensor '{}' ({}) reaches element {} of a storage of {}: the view lies outside its "
          "storage; the file is damaged",
          archive_.where(entry), p.key, view, numel == 0 ? ref.offset : last, storage_numel));
  }

  void convert(const Pending& p, const std::vector<unsigned char>& bytes,
               const std::string& entry) {
    const pickle::TensorRef& ref = *p.tensor->tensor;
    const StorageType& type = storage_type(*p.tensor);
    ir::Tensor tensor;
    tensor.shape = ref.sizes;
    tensor.dtype = *type.read_as;
    const int64_t numel = ir::numel(ref.sizes);
    tensor.data.resize(static_cast<size_t>(numel));
    const size_t dims = ref.sizes.size();
    std::vector<int64_t> index(dims, 0);
    int64_t at = ref.offset;  // element of the storage, kept inside it by check_view
    for (int64_t n = 0; n < numel; ++n) {
      const std::optional<double> value =
          decode_element(tensor.dtype, bytes.data() + static_cast<size_t>(at * type.bytes));
      if (!value)
        throw ir::Error(fmt::format(
            "{}: tensor '{}' holds an int64 at flat index {} beyond +-2^53, which a double "
            "cannot hold exactly; store it as a float tensor",
            archive_.where(entry), p.key, n));
      tensor.data[static_cast<size_t>(n)] = *value;
      for (size_t d = dims; d-- > 0;) {  // the next index, row-major
        if (++index[d] < ref.sizes[d]) {
          at += ref.strides[d];
          break;
        }
        at -= ref.strides[d] * (ref.sizes[d] - 1);
        index[d] = 0;
      }
    }
    checkpoint_.tensors.emplace(p.key, std::move(tensor));
  }

  PtArchive& archive_;
  const CheckpointOptions& options_;
  Checkpoint checkpoint_;
  uint64_t visits_ = 0;
  std::vector<Pending> pending_;
  std::set<std::string> pending_keys_;
};

}  // namespace

const std::vector<std::string>& state_dict_candidates() {
  static const std::vector<std::string> names{"state_dict", "model_state_dict", "model",
                                              "module",     "state_dict_ema",   "model_ema",
                                              "ema"};
  return names;
}

Checkpoint read_pt_archive(PtArchive& archive, const CheckpointOptions& options) {
  return TreeReader(archive, options).read();
}

}  // namespace frontend
