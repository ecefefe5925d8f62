// Fuzz target: the .ntb loader (runtime::load_program_bytes, docs/binary-format.md) on bytes
// in memory.
//
// The mutator knows the file: it walks the flatbuffer through the schema's type tables
// (fuzz/ntb_fields.h) and changes one to a few fields — tile coordinates, slice and layer
// indices, route destinations, segment offsets and sizes, attribute values, enum codes, vector
// lengths, strings, which table a reference points at — or the bytes of a parameter segment, then
// re-seals the checksums and the header (fuzz/ntb_seal.h), so the input reaches the semantic
// checks behind the checksums (segment bounds, graph references, the IR verifier, fixed-point
// attribute ranges, the profile's ranges, the core map against the mesh and the board, bindings,
// schedule). A few mutations stay plain byte mutations, sealed or not, for the frame checks.
//
// The target loads every input twice, with the synaptic weights decoded and left stored: the
// loader promises the same checks and the same error in both forms, so a difference is a finding.
// An accepted program's stored weights decode to the full load's parameters.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <string_view>

#include "fuzz/ntb_fields.h"
#include "fuzz/ntb_seal.h"
#include "ir/error.h"
#include "runtime/program.h"

// libFuzzer's byte mutation, for the mutator. Weak: the replay build (fuzz/replay_main.cpp) has no
// libFuzzer and never calls the mutator.
extern "C" __attribute__((weak)) size_t LLVMFuzzerMutate(uint8_t* data, size_t size,
                                                         size_t max_size);

namespace {

using ntb_fuzz::FlatbufferCopy;
using ntb_fuzz::Site;
using ntb_fuzz::SiteKind;

using Random = std::minstd_rand;

size_t pick(Random& rng, size_t n) { return static_cast<size_t>(rng() % n); }

bool is_signed(flatbuffers::ElementaryType t) {
  return t == flatbuffers::ET_CHAR || t == flatbuffers::ET_SHORT || t == flatbuffers::ET_INT ||
         t == flatbuffers::ET_LONG;
}

int64_t read_integer(const uint8_t* at, const Site& s) {
  uint64_t raw = 0;
  std::memcpy(&raw, at, s.width);
  if (is_signed(s.type) && s.width < 8) {
    const unsigned shift = 64 - 8 * static_cast<unsigned>(s.width);
    return static_cast<int64_t>(raw << shift) >> shift;
  }
  return static_cast<int64_t>(raw);
}

void write_integer(uint8_t* at, const Site& s, int64_t v) {
  const auto raw = static_cast<uint64_t>(v);
  std::memcpy(at, &raw, s.width);
}

// A site of the same kind and type as `like`, chosen at random among a few tries; or `like`.
const Site& similar(Random& rng, const std::vector<Site>& sites, const Site& like) {
  for (int tries = 0; tries < 16; ++tries) {
    const Site& s = sites[pick(rng, sites.size())];
    if (s.kind == like.kind && s.type == like.type && s.width == like.width) return s;
  }
  return like;
}

// Values at the edges of what the loader's checks and the kernels handle: indices around 0 and
// the small counts, the fixed-point ranges (2, 62, 126, 2^31), 2^53 and the type limits.
int64_t interesting_integer(Random& rng) {
  static const int64_t values[] = {0,
                                   1,
                                   -1,
                                   2,
                                   3,
                                   4,
                                   7,
                                   8,
                                   15,
                                   16,
                                   30,
                                   31,
                                   32,
                                   62,
                                   63,
                                   64,
                                   126,
                                   127,
                                   128,
                                   255,
                                   1024,
                                   1025,
                                   65535,
                                   int64_t{1} << 31,
                                   (int64_t{1} << 31) - 1,
                                   -(int64_t{1} << 31),
                                   int64_t{1} << 32,
                                   int64_t{1} << 53,
                                   (int64_t{1} << 53) + 1,
                                   int64_t{1} << 62,
                                   (int64_t{1} << 62) + 1,
                                   -(int64_t{1} << 62),
                                   std::numeric_limits<int64_t>::max(),
                                   std::numeric_limits<int64_t>::min()};
  return values[pick(rng, std::size(values))];
}

double interesting_real(Random& rng, double v) {
  switch (pick(rng, 16)) {
    case 0: return 0.0;
    case 1: return -0.0;
    case 2: return 1.0;
    case 3: return -1.0;
    case 4: return std::numeric_limits<double>::quiet_NaN();
    case 5: return std::numeric_limits<double>::infinity();
    case 6: return -std::numeric_limits<double>::infinity();
    case 7: return std::numeric_limits<double>::max();
    case 8: return std::numeric_limits<double>::denorm_min();
    case 9: return std::ldexp(1.0, static_cast<int>(pick(rng, 140)) - 70);
    case 10: return v * 2;
    case 11: return v / 2;
    case 12: return -v;
    case 13: return v + 1;
    case 14: return std::ldexp(1.0, 62);
    default: return std::ldexp(1.0, 31);
  }
}

void mutate_scalar(Random& rng, uint8_t* fb, const std::vector<Site>& sites, const Site& s) {
  uint8_t* at = fb + s.at;
  if (s.type == flatbuffers::ET_BOOL) {
    *at = pick(rng, 8) == 0 ? static_cast<uint8_t>(rng()) : static_cast<uint8_t>(*at == 0);
    return;
  }
  if (s.type == flatbuffers::ET_FLOAT || s.type == flatbuffers::ET_DOUBLE) {
    double v = 0;
    if (s.width == 8) std::memcpy(&v, at, 8);
    else {
      float f = 0;
      std::memcpy(&f, at, 4);
      v = f;
    }
    if (pick(rng, 4) == 0) {
      std::memcpy(at, fb + similar(rng, sites, s).at, s.width);
      return;
    }
    v = interesting_real(rng, v);
    if (s.width == 8) std::memcpy(at, &v, 8);
    else {
      const auto f = static_cast<float>(v);
      std::memcpy(at, &f, 4);
    }
    return;
  }
  const int64_t v = read_integer(at, s);
  switch (pick(rng, s.enum_codes ? 6 : 5)) {
    case 0:  // a small step, wrapping as the field's bytes would
      write_integer(at, s, static_cast<int64_t>(static_cast<uint64_t>(v) + pick(rng, 9) - 4));
      break;
    case 1: write_integer(at, s, interesting_integer(rng)); break;
    case 2: std::memcpy(at, fb + similar(rng, sites, s).at, s.width); break;
    case 3: write_integer(at, s, static_cast<int64_t>(rng()) - static_cast<int64_t>(rng())); break;
    case 4: write_integer(at, s, v ^ (int64_t{1} << pick(rng, 8 * s.width))); break;
    default: write_integer(at, s, static_cast<int64_t>(pick(rng, s.enum_codes + 1))); break;
  }
}

// A shorter vector (still inside the buffer, so the flatbuffer still verifies).
void shorten_vector(Random& rng, uint8_t* fb, const Site& s) {
  uint32_t length = 0;
  std::memcpy(&length, fb + s.at, 4);
  if (length == 0) return;
  const auto shorter = static_cast<uint32_t>(pick(rng, length));
  std::memcpy(fb + s.at, &shorter, 4);
}

// A string made shorter, one character changed, or another string copied over it (as far as it
// fits); the terminating zero the Verifier wants is kept.
void mutate_string(Random& rng, uint8_t* fb, size_t fb_size, const std::vector<Site>& sites,
                   const Site& s) {
  uint32_t length = 0;
  std::memcpy(&length, fb + s.at, 4);
  char* text = reinterpret_cast<char*>(fb + s.at + 4);
  switch (pick(rng, 3)) {
    case 0: {
      const auto shorter = static_cast<uint32_t>(pick(rng, length + 1));
      std::memcpy(fb + s.at, &shorter, 4);
      text[shorter] = '\0';
      break;
    }
    case 1:
      if (length > 0) text[pick(rng, length)] = static_cast<char>(pick(rng, 4) ? 'a' + pick(rng, 26) : rng());
      break;
    default: {
      const Site& other = similar(rng, sites, s);
      uint32_t other_length = 0;
      std::memcpy(&other_length, fb + other.at, 4);
      if (other_length > length || other.at + 4 + other_length > fb_size) break;
      std::memmove(text, fb + other.at + 4, other_length);
      text[other_length] = '\0';
      std::memcpy(fb + s.at, &other_length, 4);
      break;
    }
  }
}

// The reference at `s` pointed at the table another reference of the same type points at (a
// table shared, e.g. two slices that are one, a node twice); offsets only point forward.
void retarget_table(Random& rng, uint8_t* fb, const std::vector<Site>& sites, const Site& s) {
  for (int tries = 0; tries < 16; ++tries) {
    const Site& other = sites[pick(rng, sites.size())];
    if (other.kind != SiteKind::table_ref || other.table != s.table || other.at == s.at) continue;
    uint32_t offset = 0;
    std::memcpy(&offset, fb + other.at, 4);
    const size_t target = other.at + offset;
    if (target <= s.at) continue;
    const auto to = static_cast<uint32_t>(target - s.at);
    std::memcpy(fb + s.at, &to, 4);
    return;
  }
}

// One to four field mutations; false when the flatbuffer cannot be walked.
bool mutate_fields(Random& rng, FlatbufferCopy& fb) {
  if (!ntb_fuzz::verifies(fb)) return false;
  const std::vector<Site> sites =
      ntb_fuzz::FieldWalker(fb.data(), fb.size).walk(neurotile::schema::ProgramTypeTable());
  if (sites.empty()) return false;
  const size_t count = 1 + pick(rng, 4);
  for (size_t i = 0; i < count; ++i) {
    // Scalars most of the time: they are the indices, coordinates and figures.
    const Site* s = &sites[pick(rng, sites.size())];
    for (int tries = 0; tries < 4 && s->kind != SiteKind::scalar && pick(rng, 4) != 0; ++tries)
      s = &sites[pick(rng, sites.size())];
    switch (s->kind) {
      case SiteKind::scalar: mutate_scalar(rng, fb.data(), sites, *s); break;
      case SiteKind::vector_length: shorten_vector(rng, fb.data(), *s); break;
      case SiteKind::string: mutate_string(rng, fb.data(), fb.size, sites, *s); break;
      case SiteKind::table_ref: retarget_table(rng, fb.data(), sites, *s); break;
    }
  }
  return true;
}

// libFuzzer's byte mutation of `n` bytes at `at`, keeping their number.
void mutate_bytes_in_place(uint8_t* at, size_t n) {
  if (n == 0) return;
  const size_t kept = LLVMFuzzerMutate(at, n, n);
  if (kept < n) std::memset(at + kept, 0, n - kept);
}

// Bytes of one parameter segment changed: an integer code at its range's edge, a random byte, a
// NaN or infinity pattern, or libFuzzer's byte mutation of the whole segment.
bool mutate_segment(Random& rng, std::string& file, const FlatbufferCopy& fb) {
  if (!ntb_fuzz::verifies(fb)) return false;
  const auto* table = neurotile::schema::GetProgram(fb.data())->segments();
  if (!table || table->size() == 0 ||
      reinterpret_cast<uintptr_t>(table->Data()) % alignof(uint64_t) != 0)
    return false;
  const auto& s = *table->Get(static_cast<uint32_t>(pick(rng, table->size())));
  if (s.size_bytes() == 0 || s.offset() > file.size() || s.size_bytes() > file.size() - s.offset())
    return false;
  auto* bytes = reinterpret_cast<uint8_t*>(file.data() + s.offset());
  const auto n = static_cast<size_t>(s.size_bytes());
  static const uint8_t edges[] = {0x00, 0x01, 0x7f, 0x80, 0x81, 0xfe, 0xff, 0x7c, 0xfc};
  switch (pick(rng, 4)) {
    case 0: bytes[pick(rng, n)] = edges[pick(rng, std::size(edges))]; break;
    case 1: bytes[pick(rng, n)] = static_cast<uint8_t>(rng()); break;
    case 2: {  // the top bytes of a NaN or infinity in f16, bf16, f32 and f64 elements
      const size_t at = pick(rng, n);
      bytes[at] = pick(rng, 2) ? 0x7f : 0xff;
      if (at + 1 < n) bytes[at + 1] = pick(rng, 2) ? 0xf0 : 0x80;
      break;
    }
    default: mutate_bytes_in_place(bytes, n); break;
  }
  return true;
}

}  // namespace

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
  Random rng(seed);
  std::string file(reinterpret_cast<const char*>(data), size);
  FlatbufferCopy fb = ntb_fuzz::flatbuffer_of(file);
  const size_t choice = pick(rng, 32);
  if (fb.empty() || choice == 0) return LLVMFuzzerMutate(data, size, max_size);
  bool done = false, segments = pick(rng, 32) != 0;
  if (choice < 3) {  // plain bytes of the flatbuffer, then sealed
    mutate_bytes_in_place(fb.data(), fb.size);
    done = true;
  } else if (choice < 10) {
    done = mutate_segment(rng, file, fb);
  }
  if (!done && !mutate_fields(rng, fb)) {
    mutate_bytes_in_place(fb.data(), fb.size);
    segments = false;
  }
  ntb_fuzz::reseal(file, fb, segments);
  if (file.size() > max_size) return size;
  std::memcpy(data, file.data(), file.size());
  return file.size();
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  runtime::LoadOptions stored;
  stored.keep_synaptic_weights_stored = true;
  std::string stored_error, full_error;
  runtime::Program with_stored, full;
  try {
    with_stored = runtime::load_program_bytes(bytes, "input.ntb", stored);
  } catch (const ir::Error& e) {
    stored_error = e.what();
  }
  try {
    full = runtime::load_program_bytes(bytes, "input.ntb");
  } catch (const ir::Error& e) {
    full_error = e.what();
  }
  if (stored_error != full_error) {
    std::fprintf(stderr, "the loads with stored and with decoded weights differ:\n  stored: %s\n"
                 "  decoded: %s\n", stored_error.c_str(), full_error.c_str());
    std::abort();
  }
  if (full_error.empty()) {
    runtime::decode_stored_weights(with_stored);
    if (with_stored.graph.params.size() != full.graph.params.size()) {
      std::fprintf(stderr, "the stored weights decode to %zu params, the full load has %zu\n",
                   with_stored.graph.params.size(), full.graph.params.size());
      std::abort();
    }
    for (const auto& [key, t] : full.graph.params) {
      auto it = with_stored.graph.params.find(key);
      if (it == with_stored.graph.params.end() || it->second.shape != t.shape ||
          std::memcmp(it->second.data.data(), t.data.data(), t.data.size() * sizeof(double)) != 0) {
        std::fprintf(stderr, "param '%s' differs between the stored and the full load\n",
                     key.c_str());
        std::abort();
      }
    }
  }
  return 0;
}
