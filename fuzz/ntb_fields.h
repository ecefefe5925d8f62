// The places of a .ntb flatbuffer (runtime/schema/neurotile.fbs) that the ntb fuzz target's
// mutator changes: every scalar (in tables and in structs, vector elements included), every
// vector's length, every string and every reference to a table, found by walking the buffer with
// the schema's type tables (flatc --reflect-types), so a field added to the schema is mutated
// without a change here. The walk runs on a buffer that has passed flatbuffers' Verifier and
// still reads every byte through a bounds check.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <flatbuffers/flatbuffers.h>
#include <flatbuffers/minireflect.h>

namespace ntb_fuzz {

enum class SiteKind {
  scalar,         // a number, bool or enum code of `width` bytes
  vector_length,  // the 4-byte length of a vector of `width`-byte elements
  string,         // the 4-byte length of a string, its bytes after it
  table_ref,      // a 4-byte offset to a table of type `table`
};

struct Site {
  SiteKind kind = SiteKind::scalar;
  flatbuffers::ElementaryType type = flatbuffers::ET_UCHAR;  // scalar: its type
  size_t at = 0;       // offset in the flatbuffer
  size_t width = 0;    // scalar: its bytes; vector_length: an element's bytes
  size_t enum_codes = 0;  // an enum scalar: how many codes the enum has; else 0
  const flatbuffers::TypeTable* table = nullptr;  // table_ref: the referenced table's type
};

// Sites beyond this many are not listed (a buffer sharing tables could list one many times).
inline constexpr size_t kMaxSites = size_t{1} << 18;

class FieldWalker {
 public:
  FieldWalker(const uint8_t* buffer, size_t size) : buffer_(buffer), size_(size) {}

  // The sites of the root table of type `root`.
  std::vector<Site> walk(const flatbuffers::TypeTable* root) {
    sites_.clear();
    uint32_t offset = 0;
    if (load(0, offset)) table(offset, root, 0);
    return std::move(sites_);
  }

 private:
  template <class T>
  bool load(size_t at, T& out) const {
    if (at > size_ || sizeof(T) > size_ - at) return false;
    std::memcpy(&out, buffer_ + at, sizeof(T));
    return true;
  }

  void add(const Site& s) {
    if (sites_.size() < kMaxSites) sites_.push_back(s);
  }

  // One value of `type` at `at` (a field or a vector element).
  void value(size_t at, flatbuffers::ElementaryType type, const flatbuffers::TypeTable* ref,
             int depth) {
    if (sites_.size() >= kMaxSites) return;
    if (type == flatbuffers::ET_STRING) {
      uint32_t offset = 0;
      if (load(at, offset)) add({SiteKind::string, type, at + offset, 1, 0, nullptr});
      return;
    }
    if (type == flatbuffers::ET_SEQUENCE) {
      if (!ref) return;
      if (ref->st == flatbuffers::ST_TABLE) {
        uint32_t offset = 0;
        if (!load(at, offset)) return;
        add({SiteKind::table_ref, type, at, 4, 0, ref});
        table(at + offset, ref, depth + 1);
      } else if (ref->st == flatbuffers::ST_STRUCT) {
        structure(at, ref, depth + 1);
      }
      return;
    }
    const size_t width = flatbuffers::InlineSize(type, nullptr);
    const size_t codes = ref && ref->st == flatbuffers::ST_ENUM ? ref->num_elems : 0;
    if (at <= size_ && width <= size_ - at) add({SiteKind::scalar, type, at, width, codes, nullptr});
  }

  void field(size_t at, const flatbuffers::TypeCode& code, const flatbuffers::TypeTable* ref,
             int depth) {
    const auto type = static_cast<flatbuffers::ElementaryType>(code.base_type);
    if (!code.is_repeating) {
      value(at, type, ref, depth);
      return;
    }
    uint32_t offset = 0, length = 0;
    if (!load(at, offset) || !load(at + offset, length)) return;
    const size_t vector = at + offset;
    const size_t element =
        type == flatbuffers::ET_SEQUENCE && !ref ? 0 : flatbuffers::InlineSize(type, ref);
    if (element == 0) return;
    add({SiteKind::vector_length, type, vector, element, 0, nullptr});
    for (uint32_t i = 0; i < length && sites_.size() < kMaxSites; ++i)
      value(vector + 4 + size_t{i} * element, type, ref, depth);
  }

  void table(size_t at, const flatbuffers::TypeTable* type, int depth) {
    // The schema is not recursive; the depth bound guards a hostile buffer all the same.
    if (depth > 64) return;
    int32_t to_vtable = 0;
    uint16_t vtable_bytes = 0;
    if (!load(at, to_vtable)) return;
    const size_t vtable = at - static_cast<size_t>(static_cast<int64_t>(to_vtable));
    if (!load(vtable, vtable_bytes)) return;
    for (size_t i = 0; i < type->num_elems; ++i) {
      const size_t entry = 4 + 2 * i;
      uint16_t field_offset = 0;
      if (entry + 2 > vtable_bytes || !load(vtable + entry, field_offset) || field_offset == 0)
        continue;
      const flatbuffers::TypeCode code = type->type_codes[i];
      const flatbuffers::TypeTable* ref =
          code.sequence_ref >= 0 ? type->type_refs[code.sequence_ref]() : nullptr;
      field(at + field_offset, code, ref, depth);
    }
  }

  void structure(size_t at, const flatbuffers::TypeTable* type, int depth) {
    if (depth > 64) return;
    for (size_t i = 0; i < type->num_elems; ++i) {
      const flatbuffers::TypeCode code = type->type_codes[i];
      if (code.is_repeating) continue;  // fixed arrays: none in the schema
      const flatbuffers::TypeTable* ref =
          code.sequence_ref >= 0 ? type->type_refs[code.sequence_ref]() : nullptr;
      value(at + static_cast<size_t>(type->values[i]),
            static_cast<flatbuffers::ElementaryType>(code.base_type), ref, depth);
    }
  }

  const uint8_t* buffer_;
  size_t size_;
  std::vector<Site> sites_;
};

}  // namespace ntb_fuzz
