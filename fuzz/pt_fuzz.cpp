// Fuzz target: the PyTorch .pt reader (compiler/frontend/pt_*.cpp, pickle_machine.cpp) on any
// bytes, from memory (read_pt_buffer). A refusal (ir::Error) is the expected answer to a bad
// file; anything else is a finding. argparse.Namespace and __main__.AttributeDict (the seeds' dict
// subclass) are allowed as inert globals, so records are reached too; a file that reads is read
// again with --state-dict-key set to each of its skipped entries, so the named path is walked.
//
// LLVMFuzzerCustomMutator is structure-aware: libzip checks every entry's CRC, so a byte flipped
// inside data.pkl would only ever test the CRC check. Most mutations therefore unpack the
// archive, mutate one entry (data.pkl most often) and pack it again with fresh CRCs; the rest
// mutate the raw bytes, for the zip layer itself.
#include <zip.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <random>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"

// libFuzzer's own mutator; weak, so the replay build (which never mutates) links without it.
extern "C" __attribute__((weak)) size_t LLVMFuzzerMutate(uint8_t* data, size_t size,
                                                         size_t max_size);

namespace {

struct Entry {
  std::string name;
  std::vector<uint8_t> bytes;
};

// The entries of a zip archive in memory, or nothing when it is not one libzip opens.
std::vector<Entry> unpack(const uint8_t* data, size_t size) {
  std::vector<Entry> entries;
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(data, size, 0, &error);
  zip_t* archive = source ? zip_open_from_source(source, ZIP_RDONLY, &error) : nullptr;
  zip_error_fini(&error);
  if (!archive) {
    if (source) zip_source_free(source);
    return entries;
  }
  const zip_int64_t count = zip_get_num_entries(archive, 0);
  for (zip_int64_t i = 0; i < count && i < 64; ++i) {
    zip_stat_t stat;
    if (zip_stat_index(archive, static_cast<zip_uint64_t>(i), 0, &stat) != 0 || !stat.name ||
        stat.size > size + 4096)
      continue;
    Entry entry{stat.name, std::vector<uint8_t>(static_cast<size_t>(stat.size))};
    zip_file_t* file = zip_fopen_index(archive, static_cast<zip_uint64_t>(i), 0);
    if (!file) continue;
    const zip_int64_t got = zip_fread(file, entry.bytes.data(), entry.bytes.size());
    zip_fclose(file);
    if (got == static_cast<zip_int64_t>(entry.bytes.size())) entries.push_back(std::move(entry));
  }
  zip_discard(archive);
  return entries;
}

// The entries as a zip archive of stored entries, written to `out` if it fits in `max_size`;
// returns its size, or 0.
size_t pack(const std::vector<Entry>& entries, uint8_t* out, size_t max_size) {
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* buffer = zip_source_buffer_create(nullptr, 0, 0, &error);
  if (!buffer) return 0;
  zip_source_keep(buffer);
  zip_t* archive = zip_open_from_source(buffer, ZIP_TRUNCATE, &error);
  zip_error_fini(&error);
  size_t written = 0;
  if (archive) {
    for (const Entry& entry : entries) {
      // libzip frees the copy with the source, but keeps no buffer of 0 bytes to free.
      void* copy = entry.bytes.empty() ? nullptr : std::malloc(entry.bytes.size());
      if (copy) std::memcpy(copy, entry.bytes.data(), entry.bytes.size());
      zip_source_t* source = zip_source_buffer(archive, copy, entry.bytes.size(), copy ? 1 : 0);
      if (!source) {
        std::free(copy);
        continue;
      }
      const zip_int64_t index = zip_file_add(archive, entry.name.c_str(), source, ZIP_FL_OVERWRITE);
      if (index < 0) {
        zip_source_free(source);
        continue;
      }
      zip_set_file_compression(archive, static_cast<zip_uint64_t>(index), ZIP_CM_STORE, 0);
    }
    if (zip_close(archive) != 0) zip_discard(archive);
    if (zip_source_open(buffer) == 0) {
      zip_source_seek(buffer, 0, SEEK_END);
      const zip_int64_t n = zip_source_tell(buffer);
      zip_source_seek(buffer, 0, SEEK_SET);
      if (n > 0 && static_cast<size_t>(n) <= max_size &&
          zip_source_read(buffer, out, static_cast<zip_uint64_t>(n)) == n)
        written = static_cast<size_t>(n);
      zip_source_close(buffer);
    }
  }
  zip_source_free(buffer);
  return written;
}

// What a reader's caller relies on: every tensor holds as many values as its shape says.
void check(const frontend::Checkpoint& checkpoint) {
  for (const auto& [key, tensor] : checkpoint.tensors)
    if (static_cast<int64_t>(tensor.data.size()) != tensor.numel()) __builtin_trap();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  frontend::CheckpointOptions options;
  options.inert_globals = {"argparse.Namespace", "__main__.AttributeDict"};
  try {
    const frontend::Checkpoint checkpoint = frontend::read_pt_buffer(bytes, "input.pt", options);
    check(checkpoint);
    for (size_t i = 0; i < checkpoint.skipped.size() && i < 4; ++i) {
      options.state_dict_key = checkpoint.skipped[i].key;
      try {
        check(frontend::read_pt_buffer(bytes, "input.pt", options));
      } catch (const ir::Error&) {
      }
    }
  } catch (const ir::Error&) {
  }
  return 0;
}

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
  std::minstd_rand random(seed);
  std::vector<Entry> entries = random() % 5 == 0 ? std::vector<Entry>{} : unpack(data, size);
  if (entries.empty()) return LLVMFuzzerMutate(data, size, max_size);
  // data.pkl half the time, else any entry.
  size_t pick = random() % entries.size();
  if (random() % 2)
    for (size_t i = 0; i < entries.size(); ++i)
      if (entries[i].name.size() >= 8 &&
          entries[i].name.compare(entries[i].name.size() - 8, 8, "data.pkl") == 0)
        pick = i;
  std::vector<uint8_t>& bytes = entries[pick].bytes;
  const size_t original = bytes.size();
  const size_t capacity = original + std::min<size_t>(max_size > size ? max_size - size : 0, 4096);
  if (capacity == 0) return LLVMFuzzerMutate(data, size, max_size);
  bytes.resize(capacity);
  bytes.resize(LLVMFuzzerMutate(bytes.data(), original, capacity));
  const size_t packed = pack(entries, data, max_size);
  return packed ? packed : LLVMFuzzerMutate(data, size, max_size);
}
