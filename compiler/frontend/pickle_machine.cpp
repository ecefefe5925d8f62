// The restricted unpickler: Python's pickle virtual machine (protocols 2 to 5, the opcodes
// torch.save writes and a few more), with every global looked up in an allow-list instead of
// imported, and every REDUCE/NEWOBJ interpreted for the allowed globals instead of called.
// Nothing read from the pickle is trusted: lengths are checked against the bytes that remain
// before anything is allocated, and the stack, the marks, the memo and the value count are bounded.
#include "compiler/frontend/pickle_machine.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <map>
#include <optional>
#include <unordered_map>
#include <utility>

#include "ir/error.h"

namespace frontend::pickle {
namespace {

const char* const kResaveHint =
    "re-save the weights alone with torch.save(model.state_dict(), path) (docs/pt-reader.md)";

struct AllowedGlobal {
  const char* name;
  Role role;
};

// torch.load(weights_only=True)'s allow-list, as far as a state dict needs it; the storage types
// and dtypes (torch.FloatStorage, torch.float32, ...) are the lists below. Protocol 2 spells
// builtins "__builtin__".
constexpr std::array<AllowedGlobal, 11> kAllowed{{
    {"collections.OrderedDict", Role::ordered_dict},
    {"torch._utils._rebuild_tensor_v2", Role::rebuild_tensor},
    {"torch._utils._rebuild_parameter", Role::rebuild_parameter},
    {"torch._utils._rebuild_parameter_with_state", Role::rebuild_parameter},
    {"torch.device", Role::device},
    {"torch.Size", Role::size},
    {"_codecs.encode", Role::codecs_encode},
    {"builtins.set", Role::set},
    {"builtins.frozenset", Role::set},
    {"__builtin__.set", Role::set},
    {"__builtin__.frozenset", Role::set},
}};

constexpr std::array<const char*, 18> kStorageTypes{
    "FloatStorage",        "DoubleStorage",       "HalfStorage",        "BFloat16Storage",
    "ByteStorage",         "CharStorage",         "ShortStorage",       "IntStorage",
    "LongStorage",         "BoolStorage",         "ComplexHalfStorage", "ComplexFloatStorage",
    "ComplexDoubleStorage", "QInt8Storage",       "QUInt8Storage",      "QInt32Storage",
    "QUInt4x2Storage",     "QUInt2x4Storage"};

constexpr std::array<const char*, 26> kDtypes{
    "float32", "float", "float64", "double", "float16", "half", "bfloat16", "uint8",
    "int8",    "int16", "short",   "int32",  "int",     "int64", "long",    "bool",
    "complex32", "complex64", "cfloat", "complex128", "cdouble", "qint8", "quint8", "qint32",
    "quint4x2", "float8_e4m3fn"};

std::optional<Role> allowed_role(const std::string& module, const std::string& name) {
  const std::string full = module + "." + name;
  for (const AllowedGlobal& g : kAllowed)
    if (full == g.name) return g.role;
  if (module == "torch") {
    for (const char* s : kStorageTypes)
      if (name == s) return Role::storage_type;
    for (const char* d : kDtypes)
      if (name == d) return Role::dtype;
  }
  return std::nullopt;
}

const char* opcode_name(unsigned char op) {
  switch (op) {
    case '(': return "MARK";
    case '.': return "STOP";
    case '0': return "POP";
    case '1': return "POP_MARK";
    case '2': return "DUP";
    case 'F': return "FLOAT";
    case 'I': return "INT";
    case 'J': return "BININT";
    case 'K': return "BININT1";
    case 'L': return "LONG";
    case 'M': return "BININT2";
    case 'N': return "NONE";
    case 'P': return "PERSID";
    case 'Q': return "BINPERSID";
    case 'R': return "REDUCE";
    case 'S': return "STRING";
    case 'T': return "BINSTRING";
    case 'U': return "SHORT_BINSTRING";
    case 'V': return "UNICODE";
    case 'X': return "BINUNICODE";
    case 'a': return "APPEND";
    case 'b': return "BUILD";
    case 'c': return "GLOBAL";
    case 'd': return "DICT";
    case '}': return "EMPTY_DICT";
    case 'e': return "APPENDS";
    case 'g': return "GET";
    case 'h': return "BINGET";
    case 'i': return "INST";
    case 'j': return "LONG_BINGET";
    case 'l': return "LIST";
    case ']': return "EMPTY_LIST";
    case 'o': return "OBJ";
    case 'p': return "PUT";
    case 'q': return "BINPUT";
    case 'r': return "LONG_BINPUT";
    case 's': return "SETITEM";
    case 't': return "TUPLE";
    case ')': return "EMPTY_TUPLE";
    case 'u': return "SETITEMS";
    case 'G': return "BINFLOAT";
    case 0x80: return "PROTO";
    case 0x81: return "NEWOBJ";
    case 0x82: return "EXT1";
    case 0x83: return "EXT2";
    case 0x84: return "EXT4";
    case 0x85: return "TUPLE1";
    case 0x86: return "TUPLE2";
    case 0x87: return "TUPLE3";
    case 0x88: return "NEWTRUE";
    case 0x89: return "NEWFALSE";
    case 0x8a: return "LONG1";
    case 0x8b: return "LONG4";
    case 'B': return "BINBYTES";
    case 'C': return "SHORT_BINBYTES";
    case 0x8c: return "SHORT_BINUNICODE";
    case 0x8d: return "BINUNICODE8";
    case 0x8e: return "BINBYTES8";
    case 0x8f: return "EMPTY_SET";
    case 0x90: return "ADDITEMS";
    case 0x91: return "FROZENSET";
    case 0x92: return "NEWOBJ_EX";
    case 0x93: return "STACK_GLOBAL";
    case 0x94: return "MEMOIZE";
    case 0x95: return "FRAME";
    case 0x96: return "BYTEARRAY8";
    case 0x97: return "NEXT_BUFFER";
    case 0x98: return "READONLY_BUFFER";
    default: return nullptr;
  }
}

const char* kind_name(Kind kind) {
  switch (kind) {
    case Kind::none: return "None";
    case Kind::boolean: return "bool";
    case Kind::integer: return "int";
    case Kind::big_integer: return "int";
    case Kind::floating: return "float";
    case Kind::string: return "string";
    case Kind::bytes: return "bytes";
    case Kind::tuple: return "tuple";
    case Kind::list: return "list";
    case Kind::set: return "set";
    case Kind::dict: return "dict";
    case Kind::global: return "global";
    case Kind::storage: return "storage";
    case Kind::tensor: return "tensor";
    case Kind::dtype: return "dtype";
    case Kind::device: return "device";
    case Kind::record: return "record";
  }
  return "value";
}

class Machine {
 public:
  Machine(const unsigned char* data, size_t size, const std::vector<std::string>& inert,
          const std::string& where, const Limits& limits)
      : data_(data), size_(size), inert_(inert), where_(where), limits_(limits) {}

  Unpickled run() {
    if (size_ < 2 || data_[0] != 0x80)
      fail_at(0, "the pickle does not start with PROTO: protocols 0 and 1 are not read; " +
                     std::string(kResaveHint));
    for (;;) {
      if (pos_ >= size_) fail_at(pos_, "the pickle ends without STOP (it is truncated)");
      op_pos_ = pos_;
      const unsigned char op = data_[pos_++];
      if (op == '.') break;
      step(op);
    }
    Unpickled result;
    result.root = pop();
    result.arena = std::move(arena_);
    return result;
  }

 private:
  [[noreturn]] void fail_at(size_t offset, const std::string& what) const {
    throw ir::Error(fmt::format("{}, byte {}: {}", where_, offset, what));
  }
  [[noreturn]] void fail(const std::string& what) const {
    const char* name = op_pos_ < size_ ? opcode_name(data_[op_pos_]) : nullptr;
    fail_at(op_pos_, fmt::format("{} {}", name ? name : "opcode", what));
  }

  Value* make(Kind kind) {
    if (arena_.size() >= limits_.max_values)
      fail(fmt::format("would create more than {} values, the limit of the reader; {}",
                       limits_.max_values, kResaveHint));
    arena_.push_back(std::make_unique<Value>());
    arena_.back()->kind = kind;
    return arena_.back().get();
  }

  void push(Value* v) {
    if (stack_.size() >= limits_.max_stack)
      fail(fmt::format("would make the stack deeper than {} values, the limit of the reader (the "
                       "pickle nests too deeply); {}",
                       limits_.max_stack, kResaveHint));
    stack_.push_back(v);
  }
  Value* pop() {
    if (stack_.size() <= floor())
      fail("needs a value, but the stack is empty (the pickle is damaged)");
    Value* v = stack_.back();
    stack_.pop_back();
    return v;
  }
  Value* top() {
    if (stack_.size() <= floor())
      fail("needs a value, but the stack is empty (the pickle is damaged)");
    return stack_.back();
  }
  size_t floor() const { return marks_.empty() ? 0 : marks_.back(); }
  std::vector<Value*> pop_mark() {
    if (marks_.empty()) fail("needs a MARK, but none is open (the pickle is damaged)");
    const size_t mark = marks_.back();
    marks_.pop_back();
    std::vector<Value*> items(stack_.begin() + static_cast<std::ptrdiff_t>(mark), stack_.end());
    stack_.resize(mark);
    return items;
  }

  const unsigned char* take(uint64_t n) {
    if (n > size_ - pos_)
      fail(fmt::format("needs {} bytes, but only {} remain (the pickle is truncated)", n,
                       size_ - pos_));
    const unsigned char* p = data_ + pos_;
    pos_ += static_cast<size_t>(n);
    return p;
  }
  uint64_t unsigned_le(size_t n) {
    const unsigned char* p = take(n);
    uint64_t v = 0;
    for (size_t i = n; i-- > 0;) v = (v << 8) | p[i];
    return v;
  }
  std::string line() {
    const void* end = std::memchr(data_ + pos_, '\n', size_ - pos_);
    if (!end) fail("needs a line ending in a newline, but the pickle ends first (it is truncated)");
    const size_t n = static_cast<size_t>(static_cast<const unsigned char*>(end) - (data_ + pos_));
    std::string s(reinterpret_cast<const char*>(data_ + pos_), n);
    pos_ += n + 1;
    return s;
  }

  Value* text_value(Kind kind, uint64_t length) {
    const unsigned char* p = take(length);
    Value* v = make(kind);
    v->text.assign(reinterpret_cast<const char*>(p), static_cast<size_t>(length));
    return v;
  }
  Value* integer_value(int64_t i) {
    Value* v = make(Kind::integer);
    v->integer = i;
    return v;
  }
  Value* sequence(Kind kind, std::vector<Value*> items) {
    Value* v = make(kind);
    v->items = std::move(items);
    return v;
  }

  void memo_put(uint64_t index) {
    if (index >= limits_.max_memo_index)
      fail(fmt::format("memo index {} is beyond the reader's limit of {} (the pickle is damaged "
                       "or hostile); {}",
                       index, limits_.max_memo_index, kResaveHint));
    memo_[index] = top();
  }
  void memo_get(uint64_t index) {
    const auto found = memo_.find(index);
    if (found == memo_.end())
      fail(fmt::format("memo index {} was never stored (the pickle is damaged)", index));
    push(found->second);
  }

  // The dict keys and list positions being filled by a batch (MARK ... SETITEMS/APPENDS): where
  // in the file's tree the current opcode is, for messages ("'state_dict.hook'"). A dict filled
  // by a lone SETITEM cannot be told from a finished value on the stack and is left out.
  std::string key_path() const {
    std::string path;
    for (size_t m = 0; m < marks_.size(); ++m) {
      const size_t begin = marks_[m];
      if (begin == 0) continue;
      const Value* container = stack_[begin - 1];
      const size_t end = m + 1 < marks_.size() ? marks_[m + 1] : stack_.size();
      if (end <= begin) continue;
      std::string part;
      if (container->kind == Kind::dict) {
        const Value* key = stack_[begin + 2 * ((end - begin - 1) / 2)];
        if (key->kind == Kind::string) part = key->text;
        else if (key->kind == Kind::integer) part = std::to_string(key->integer);
      } else if (container->kind == Kind::list) {
        part = std::to_string(container->items.size() + (end - begin - 1));
      }
      if (!part.empty()) path += (path.empty() ? "" : ".") + part;
    }
    return path.empty() ? "the top level" : "'" + path + "'";
  }

  Value* global(const std::string& module, const std::string& name) {
    const std::string full = module + "." + name;
    Value* v = make(Kind::global);
    v->text = full;
    if (const std::optional<Role> role = allowed_role(module, name)) {
      v->role = *role;
      if (*role == Role::storage_type || *role == Role::dtype) v->text = name;
      return v;
    }
    if (std::find(inert_.begin(), inert_.end(), full) != inert_.end()) {
      v->role = Role::inert;
      return v;
    }
    std::string listed;
    for (const std::string& g : allowed_global_names()) listed += (listed.empty() ? "" : ", ") + g;
    fail(fmt::format(
        "'{}' while building {}: this global is not one a state dict needs ({}), and nothing is "
        "ever imported or called; {}; or, if '{}' is only metadata outside the weights, pass "
        "--allow-global {} to read its instances as inert records (never called)",
        full, key_path(), listed, kResaveHint, full, full));
  }

  static bool is_int(const Value* v) { return v->kind == Kind::integer; }
  std::vector<int64_t> int_tuple(const Value* v, const char* what) {
    if (v->kind != Kind::tuple)
      fail(fmt::format("of _rebuild_tensor_v2: {} is a {}, expected a tuple of ints", what,
                       kind_name(v->kind)));
    std::vector<int64_t> out;
    out.reserve(v->items.size());
    for (const Value* item : v->items) {
      if (!is_int(item) || item->integer < 0)
        fail(fmt::format("of _rebuild_tensor_v2: {} holds a {}, expected non-negative ints", what,
                         kind_name(item->kind)));
      out.push_back(item->integer);
    }
    return out;
  }

  Value* rebuild_tensor(const std::vector<Value*>& args) {
    if (args.size() < 4 || args.size() > 7)
      fail(fmt::format("of _rebuild_tensor_v2 has {} arguments, expected (storage, offset, size, "
                       "stride, requires_grad, backward_hooks[, metadata])",
                       args.size()));
    if (args[0]->kind != Kind::storage)
      fail(fmt::format("of _rebuild_tensor_v2: its storage is a {}, expected a persistent storage "
                       "id", kind_name(args[0]->kind)));
    if (!is_int(args[1]) || args[1]->integer < 0)
      fail("of _rebuild_tensor_v2: its storage offset is not a non-negative int");
    auto ref = std::make_unique<TensorRef>();
    ref->storage = args[0];
    ref->offset = args[1]->integer;
    ref->sizes = int_tuple(args[2], "its size");
    ref->strides = int_tuple(args[3], "its stride");
    if (ref->sizes.size() != ref->strides.size())
      fail(fmt::format("of _rebuild_tensor_v2: size has {} dimensions but stride {}",
                       ref->sizes.size(), ref->strides.size()));
    Value* v = make(Kind::tensor);
    v->tensor = std::move(ref);
    return v;
  }

  Value* apply(Value* callable, std::vector<Value*> args, bool is_new_object) {
    if (callable->kind != Kind::global)
      fail(fmt::format("calls a {}, which is not a global (the pickle is damaged)",
                       kind_name(callable->kind)));
    switch (callable->role) {
      case Role::ordered_dict: {
        Value* d = make(Kind::dict);
        if (!args.empty() && (args[0]->kind == Kind::list || args[0]->kind == Kind::tuple))
          for (Value* pair : args[0]->items) {
            if (pair->kind != Kind::tuple || pair->items.size() != 2)
              fail("of OrderedDict: an item is not a (key, value) pair");
            d->items.push_back(pair->items[0]);
            d->items.push_back(pair->items[1]);
          }
        return d;
      }
      case Role::rebuild_tensor:
        if (is_new_object) break;
        return rebuild_tensor(args);
      case Role::rebuild_parameter:
        if (is_new_object) break;
        if (args.empty() || args[0]->kind != Kind::tensor)
          fail("of _rebuild_parameter: its data is not a tensor");
        return args[0];
      case Role::device: {
        if (is_new_object) break;
        if (args.empty() || args[0]->kind != Kind::string)
          fail("of torch.device: its type is not a string");
        Value* v = make(Kind::device);
        v->text = args[0]->text;
        if (args.size() > 1 && is_int(args[1])) v->text += ":" + std::to_string(args[1]->integer);
        return v;
      }
      case Role::size:
        if (args.empty() || args[0]->kind != Kind::tuple)
          return sequence(Kind::tuple, {});
        return sequence(Kind::tuple, args[0]->items);
      case Role::codecs_encode: {
        if (is_new_object) break;
        if (args.empty() || args[0]->kind != Kind::string)
          fail("of _codecs.encode: its text is not a string");
        Value* v = make(Kind::bytes);
        const bool latin1 = args.size() > 1 && args[1]->kind == Kind::string &&
                            (args[1]->text == "latin1" || args[1]->text == "latin-1");
        v->text = latin1 ? utf8_to_latin1(args[0]->text) : args[0]->text;
        return v;
      }
      case Role::set:
        if (!args.empty() && (args[0]->kind == Kind::list || args[0]->kind == Kind::tuple))
          return sequence(Kind::set, args[0]->items);
        return sequence(Kind::set, {});
      case Role::inert: {
        Value* v = sequence(Kind::record, std::move(args));
        v->text = callable->text;
        return v;
      }
      case Role::storage_type:
      case Role::dtype:
        break;
    }
    const bool torch_name = callable->role == Role::storage_type || callable->role == Role::dtype;
    fail(fmt::format("{} '{}{}', which the reader does not build that way (the pickle is damaged)",
                     is_new_object ? "instantiates" : "calls", torch_name ? "torch." : "",
                     callable->text));
  }

  // Latin-1 text held as UTF-8 (as the pickle stores str) back to its bytes; a code point above
  // 255 cannot come from _codecs.encode(..., 'latin1') of real bytes.
  std::string utf8_to_latin1(const std::string& s) {
    std::string out;
    for (size_t i = 0; i < s.size(); ++i) {
      const auto c = static_cast<unsigned char>(s[i]);
      if (c < 0x80) {
        out += static_cast<char>(c);
      } else if ((c == 0xc2 || c == 0xc3) && i + 1 < s.size()) {
        out += static_cast<char>(((c & 0x03) << 6) | (static_cast<unsigned char>(s[++i]) & 0x3f));
      } else {
        fail("of _codecs.encode: the text is not latin-1 (the pickle is damaged)");
      }
    }
    return out;
  }

  Value* persistent_load(Value* pid) {
    if (pid->kind != Kind::tuple || pid->items.size() != 5 ||
        pid->items[0]->kind != Kind::string || pid->items[0]->text != "storage")
      fail("id is not ('storage', type, key, location, numel), the only persistent id of a "
           "PyTorch checkpoint (the pickle is damaged)");
    const Value* type = pid->items[1];
    const Value* key = pid->items[2];
    const Value* numel = pid->items[4];
    if (type->kind != Kind::global || type->role != Role::storage_type)
      fail("id names a storage type that is not a torch.<Type>Storage");
    if (key->kind != Kind::string) fail("id's storage key is not a string");
    if (!is_int(numel) || numel->integer < 0) fail("id's element count is not a non-negative int");
    Value* v = make(Kind::storage);
    v->storage = std::make_unique<StorageRef>(StorageRef{type->text, key->text, numel->integer});
    return v;
  }

  void step(unsigned char op) {
    switch (op) {
      case 0x80: {  // PROTO
        const uint64_t protocol = unsigned_le(1);
        if (protocol < 2 || protocol > 5)
          fail(fmt::format("{}: protocols 2 to 5 are read; {}", protocol, kResaveHint));
        return;
      }
      case 0x95: {  // FRAME: a length hint; the opcodes inside are read as they come
        const uint64_t n = unsigned_le(8);
        if (n > size_ - pos_)
          fail(fmt::format("declares {} bytes, but only {} remain (the pickle is truncated)", n,
                           size_ - pos_));
        return;
      }
      case '}': push(make(Kind::dict)); return;
      case ']': push(make(Kind::list)); return;
      case ')': push(make(Kind::tuple)); return;
      case 0x8f: push(make(Kind::set)); return;
      case 'N': push(make(Kind::none)); return;
      case 0x88:
      case 0x89: {
        Value* v = make(Kind::boolean);
        v->integer = op == 0x88;
        push(v);
        return;
      }
      case '(':
        if (marks_.size() >= limits_.max_marks)
          fail(fmt::format("would open more than {} MARKs, the limit of the reader (the pickle "
                           "nests too deeply); {}",
                           limits_.max_marks, kResaveHint));
        marks_.push_back(stack_.size());
        return;
      case '0': pop(); return;
      case '1': pop_mark(); return;
      case '2': push(top()); return;
      case 'q': memo_put(unsigned_le(1)); return;
      case 'r': memo_put(unsigned_le(4)); return;
      case 0x94: memo_put(memo_.size()); return;
      case 'h': memo_get(unsigned_le(1)); return;
      case 'j': memo_get(unsigned_le(4)); return;
      case 'J': push(integer_value(static_cast<int32_t>(static_cast<uint32_t>(unsigned_le(4)))));
        return;
      case 'K': push(integer_value(static_cast<int64_t>(unsigned_le(1)))); return;
      case 'M': push(integer_value(static_cast<int64_t>(unsigned_le(2)))); return;
      case 0x8a: long_value(unsigned_le(1)); return;
      case 0x8b: long_value(unsigned_le(4)); return;
      case 'G': {
        const uint64_t bits = __builtin_bswap64(unsigned_le(8));  // big-endian IEEE 754
        Value* v = make(Kind::floating);
        std::memcpy(&v->floating, &bits, sizeof bits);
        push(v);
        return;
      }
      case 'X': push(text_value(Kind::string, unsigned_le(4))); return;
      case 0x8c: push(text_value(Kind::string, unsigned_le(1))); return;
      case 0x8d: push(text_value(Kind::string, unsigned_le(8))); return;
      case 'T': push(text_value(Kind::string, unsigned_le(4))); return;
      case 'U': push(text_value(Kind::string, unsigned_le(1))); return;
      case 'B': push(text_value(Kind::bytes, unsigned_le(4))); return;
      case 'C': push(text_value(Kind::bytes, unsigned_le(1))); return;
      case 0x8e: push(text_value(Kind::bytes, unsigned_le(8))); return;
      case 'c': {
        const std::string module = line();
        const std::string name = line();
        push(global(module, name));
        return;
      }
      case 0x93: {
        Value* name = pop();
        Value* module = pop();
        if (name->kind != Kind::string || module->kind != Kind::string)
          fail("needs two strings (module, name) on the stack (the pickle is damaged)");
        push(global(module->text, name->text));
        return;
      }
      case 'R': {
        Value* args = pop();
        Value* callable = pop();
        if (args->kind != Kind::tuple) fail("has arguments that are not a tuple (the pickle is damaged)");
        push(apply(callable, args->items, false));
        return;
      }
      case 0x81: {
        Value* args = pop();
        Value* cls = pop();
        if (args->kind != Kind::tuple) fail("has arguments that are not a tuple (the pickle is damaged)");
        push(apply(cls, args->items, true));
        return;
      }
      case 0x92: {
        pop();  // kwargs: a record keeps its positional arguments only
        Value* args = pop();
        Value* cls = pop();
        if (args->kind != Kind::tuple) fail("has arguments that are not a tuple (the pickle is damaged)");
        push(apply(cls, args->items, true));
        return;
      }
      case 'b': {
        // The state of an OrderedDict (its _metadata), of a parameter or of an inert record:
        // never needed for the weights, and never applied through code.
        Value* state = pop();
        Value* target = top();
        if (target->kind == Kind::record) target->items.push_back(state);
        else if (target->kind != Kind::dict && target->kind != Kind::tensor)
          fail(fmt::format("sets the state of a {}, which the reader does not build (the pickle "
                           "is damaged)", kind_name(target->kind)));
        return;
      }
      case 'Q': push(persistent_load(pop())); return;
      case 't': push(sequence(Kind::tuple, pop_mark())); return;
      case 0x85:
      case 0x86:
      case 0x87: {
        const size_t n = static_cast<size_t>(op - 0x84);
        std::vector<Value*> items(n);
        for (size_t i = n; i-- > 0;) items[i] = pop();
        push(sequence(Kind::tuple, std::move(items)));
        return;
      }
      case 's': {
        Value* value = pop();
        Value* key = pop();
        Value* dict = top();
        if (dict->kind != Kind::dict && dict->kind != Kind::record)
          fail(fmt::format("on a {}, not a dict", kind_name(dict->kind)));
        dict->items.push_back(key);
        dict->items.push_back(value);
        return;
      }
      case 'u': {
        std::vector<Value*> items = pop_mark();
        Value* dict = top();
        if (dict->kind != Kind::dict && dict->kind != Kind::record)
          fail(fmt::format("on a {}, not a dict", kind_name(dict->kind)));
        if (items.size() % 2) fail("has a key without a value (the pickle is damaged)");
        dict->items.insert(dict->items.end(), items.begin(), items.end());
        return;
      }
      case 'a': {
        Value* value = pop();
        Value* list = top();
        if (list->kind != Kind::list && list->kind != Kind::record)
          fail(fmt::format("on a {}, not a list", kind_name(list->kind)));
        list->items.push_back(value);
        return;
      }
      case 'e':
      case 0x90: {
        std::vector<Value*> items = pop_mark();
        Value* list = top();
        const Kind want = op == 'e' ? Kind::list : Kind::set;
        if (list->kind != want && list->kind != Kind::record)
          fail(fmt::format("on a {}, not a {}", kind_name(list->kind), kind_name(want)));
        list->items.insert(list->items.end(), items.begin(), items.end());
        return;
      }
      case 0x91: push(sequence(Kind::set, pop_mark())); return;
      default: break;
    }
    const char* name = opcode_name(op);
    if (name)
      fail(fmt::format("is not read: a state dict saved by torch.save does not need it; {}",
                       kResaveHint));
    fail_at(op_pos_, fmt::format("0x{:02x} is not a pickle opcode (the file is damaged)", op));
  }

  // LONG1/LONG4: a little-endian two's-complement integer of n bytes.
  void long_value(uint64_t n) {
    const unsigned char* p = take(n);
    if (n > 8) {
      Value* v = make(Kind::big_integer);
      v->integer = static_cast<int64_t>(n);
      push(v);
      return;
    }
    uint64_t bits = 0;
    for (size_t i = static_cast<size_t>(n); i-- > 0;) bits = (bits << 8) | p[i];
    if (n > 0 && n < 8 && (p[n - 1] & 0x80)) bits |= ~uint64_t{0} << (8 * n);
    int64_t value = 0;
    std::memcpy(&value, &bits, sizeof value);
    push(integer_value(value));
  }

  const unsigned char* data_;
  size_t size_;
  const std::vector<std::string>& inert_;
  const std::string& where_;
  const Limits& limits_;
  size_t pos_ = 0;
  size_t op_pos_ = 0;
  std::vector<Value*> stack_;
  std::vector<size_t> marks_;
  std::unordered_map<uint64_t, Value*> memo_;
  std::vector<std::unique_ptr<Value>> arena_;
};

}  // namespace

std::vector<std::string> allowed_global_names() {
  std::vector<std::string> names;
  for (const AllowedGlobal& g : kAllowed)
    if (std::string(g.name).rfind("__builtin__.", 0) != 0) names.push_back(g.name);
  names.push_back("torch.<Type>Storage");
  names.push_back("torch.<dtype>");
  return names;
}

Unpickled unpickle(const unsigned char* data, size_t size,
                   const std::vector<std::string>& inert_globals, const std::string& where,
                   const Limits& limits) {
  return Machine(data, size, inert_globals, where, limits).run();
}

}  // namespace frontend::pickle
