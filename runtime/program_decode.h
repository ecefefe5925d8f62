// Flatbuffer tables -> the in-memory program (the loader's second half; runtime/program.cpp
// checks the frame first). Decoding checks what the objects cannot express: enum values in
// range, known op names, attribute kinds with their field present, unique keys and roles, and
// the segments (bounds, alignment, order, sizes, checksums). Index ranges and the semantic rules
// are left to runtime/program_check.h, which runs on the decoded objects.
#pragma once

#include <cstdint>
#include <map>
#include <vector>
#include <string>
#include <string_view>

#include "ir/error.h"

#include "runtime/program.h"
#include "runtime/schema/neurotile_generated.h"

namespace runtime::decode {

namespace fbs = ::neurotile::schema;

// Where the flatbuffer's segments may lie: the whole file and the first byte after the
// flatbuffer's 64-byte padding.
struct FileView {
  std::string_view bytes;
  uint64_t flatbuffer_end = 0;   // kHeaderBytes + flatbuffer size
  uint64_t segments_begin = 0;   // segments_start(flatbuffer size)
};

// The graph with its parameters read from their segments. Also checks that the file ends
// exactly where the last segment (or, without segments, the flatbuffer) ends. With `stored`, the
// integer weights of fixed-point conv2d and linear nodes read by no other node go there instead
// of into the graph's params (Program::stored_weights), pointing into file.bytes.
ir::Graph graph(const fbs::Program& program, const FileView& file,
                std::map<std::string, StoredTensor>* stored = nullptr);

HardwareProfile hardware_profile(const fbs::HardwareProfile* profile);
mapping::CoreMap core_map(const fbs::CoreMap* map);
std::vector<Binding> bindings(const flatbuffers::Vector<flatbuffers::Offset<fbs::Binding>>* list,
                              const char* role);
std::vector<ScheduleStep> schedule(const flatbuffers::Vector<const fbs::ScheduleStep*>* steps);

// flatbuffers 2.0.8's Verifier checks only that a vector's length field is 4-byte aligned, so a
// hostile buffer can misalign a vector of 8-byte elements, and reading one would be undefined
// behaviour. The loader's copy of the flatbuffer is 8-byte aligned, so an address check is an
// offset check. An empty vector holds nothing to misread (and the builder does not align it).
// Throws ir::Error naming `what`.
inline void require_aligned(const uint8_t* data, size_t alignment, const std::string& what) {
  if (reinterpret_cast<uintptr_t>(data) % alignment != 0)
    throw ir::Error(what + " is a vector of " + std::to_string(alignment) + "-byte elements that "
                    "does not start on a multiple of " + std::to_string(alignment) +
                    " bytes: the flatbuffer is corrupt");
}

inline std::string text(const flatbuffers::String* s) { return s ? s->str() : std::string(); }

// The elements of a scalar vector (absent: none), alignment checked.
template <class T>
std::vector<T> list(const flatbuffers::Vector<T>* v, const std::string& what) {
  if (!v || v->size() == 0) return {};
  require_aligned(v->Data(), alignof(T), what);
  return std::vector<T>(v->begin(), v->end());
}

// A vector of structs (absent: none), alignment checked.
template <class T>
const flatbuffers::Vector<const T*>* structs(const flatbuffers::Vector<const T*>* v,
                                             const std::string& what) {
  if (v && v->size() > 0) require_aligned(v->Data(), alignof(T), what);
  return v;
}

// The checked conversion of a flatbuffer enum: throws ir::Error naming `what` when the stored
// value is not one of the enum's.
template <class To, class From>
To enum_value(From stored, const std::string& what) {
  const auto raw = static_cast<int64_t>(stored);
  if (raw < static_cast<int64_t>(From::MIN) || raw > static_cast<int64_t>(From::MAX))
    throw ir::Error(what + " has the unknown code " + std::to_string(raw) + " (codes " +
                    std::to_string(static_cast<int64_t>(From::MIN)) + " to " +
                    std::to_string(static_cast<int64_t>(From::MAX)) + ")");
  return static_cast<To>(raw);
}

}  // namespace runtime::decode
