// Re-sealing a mutated .ntb (docs/binary-format.md): the header's magic, version and reserved
// bytes set right, each segment's FNV-1a checksum recomputed from its bytes and written into the
// segment table, then the flatbuffer's checksum into the header; so that a mutation behind the
// checksums reaches the loader's semantic checks instead of stopping at the first checksum.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "runtime/binary_layout.h"
#include "runtime/checksum.h"
#include "runtime/schema/neurotile_generated.h"

namespace ntb_fuzz {

namespace fbs = ::neurotile::schema;

// The flatbuffer of a binary whose header gives it a size inside the file, copied to an 8-byte
// aligned buffer; empty when the header cannot be read.
struct FlatbufferCopy {
  std::vector<uint64_t> words;
  size_t size = 0;
  uint8_t* data() { return reinterpret_cast<uint8_t*>(words.data()); }
  const uint8_t* data() const { return reinterpret_cast<const uint8_t*>(words.data()); }
  bool empty() const { return size == 0; }
};

inline FlatbufferCopy flatbuffer_of(std::string_view file) {
  FlatbufferCopy copy;
  if (file.size() < runtime::kHeaderBytes) return copy;
  const runtime::BinaryHeader header = runtime::decode_header(file);
  if (header.flatbuffer_bytes < 8 || header.flatbuffer_bytes > file.size() - runtime::kHeaderBytes)
    return copy;
  copy.size = static_cast<size_t>(header.flatbuffer_bytes);
  copy.words.assign((copy.size + 7) / 8, 0);
  std::memcpy(copy.data(), file.data() + runtime::kHeaderBytes, copy.size);
  return copy;
}

// Whether `fb` passes the loader's flatbuffer verification (runtime/program.cpp).
inline bool verifies(const FlatbufferCopy& fb) {
  if (fb.empty() || !flatbuffers::BufferHasIdentifier(fb.data(), runtime::kFlatbufferIdentifier))
    return false;
  flatbuffers::Verifier verifier(fb.data(), fb.size, 64,
                                 static_cast<flatbuffers::uoffset_t>(fb.size / 4 + 16));
  return fbs::VerifyProgramBuffer(verifier);
}

// Writes `fb` back into `file` (same size) with a fresh header: every segment that lies inside
// the file gets the checksum of its bytes when `segments` is set (a segment table that does not
// start on 8 bytes is left alone, as the loader refuses it), then the header gets the
// flatbuffer's size and checksum.
inline void reseal(std::string& file, FlatbufferCopy& fb, bool segments) {
  if (segments && verifies(fb)) {
    const auto* table = fbs::GetProgram(fb.data())->segments();
    const size_t checksum_at =
        static_cast<size_t>(fbs::SegmentTypeTable()->values[3]);  // Segment.checksum
    if (table && table->size() > 0 &&
        reinterpret_cast<uintptr_t>(table->Data()) % alignof(uint64_t) == 0)
      for (uint32_t i = 0; i < table->size(); ++i) {
        const fbs::Segment& s = *table->Get(i);
        if (s.offset() > file.size() || s.size_bytes() > file.size() - s.offset()) continue;
        const uint64_t sum = runtime::fnv1a64(std::string_view(file).substr(
            static_cast<size_t>(s.offset()), static_cast<size_t>(s.size_bytes())));
        const size_t at = static_cast<size_t>(reinterpret_cast<const uint8_t*>(&s) - fb.data());
        std::memcpy(fb.data() + at + checksum_at, &sum, sizeof sum);
      }
  }
  runtime::BinaryHeader header;
  header.flatbuffer_bytes = fb.size;
  header.flatbuffer_checksum =
      runtime::fnv1a64(std::string_view(reinterpret_cast<const char*>(fb.data()), fb.size));
  const std::string head = runtime::encode_header(header);
  std::memcpy(file.data(), head.data(), head.size());
  std::memcpy(file.data() + runtime::kHeaderBytes, fb.data(), fb.size);
}

}  // namespace ntb_fuzz
