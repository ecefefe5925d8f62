// Fuzz target: the safetensors reader (compiler/frontend/safetensors.cpp) on any bytes. A refusal
// (ir::Error) is the expected answer to a bad file; anything else is a finding.
//
// The mutator keeps the container's one seal: most mutations change the JSON header or the data
// section alone and then rewrite the 8-byte header length to match, so they reach the header's
// and the tiling's checks instead of failing the length check; the rest mutate the bytes as
// they are (the length field included).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "compiler/frontend/checkpoint.h"
#include "fuzz/refusal.h"
#include "fuzz/scratch_file.h"
#include "ir/error.h"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace {

uint64_t load_u64_le(const uint8_t* bytes) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | bytes[i];
  return v;
}

void store_u64_le(uint64_t v, uint8_t* bytes) {
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<uint8_t>(v >> (8 * i));
}

}  // namespace

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size,
                                          unsigned int seed) {
  if (size < 8 || max_size < 8 || seed % 4 == 0) return LLVMFuzzerMutate(data, size, max_size);
  const uint64_t header_bytes = load_u64_le(data);
  if (header_bytes > size - 8) return LLVMFuzzerMutate(data, size, max_size);
  const size_t header = static_cast<size_t>(header_bytes);
  if (size == max_size) return LLVMFuzzerMutate(data, size, max_size);  // no room to grow a part
  std::vector<uint8_t> part;
  if (seed % 2 == 1) {  // the JSON header, then the length that says where it ends
    const size_t rest = size - 8 - header;
    part.assign(data + 8, data + 8 + header);
    part.resize(max_size - 8 - rest);
    const size_t mutated = LLVMFuzzerMutate(part.data(), header, part.size());
    std::memmove(data + 8 + mutated, data + 8 + header, rest);
    std::memcpy(data + 8, part.data(), mutated);
    store_u64_le(mutated, data);
    return 8 + mutated + rest;
  }
  // The data section: its size changes, the header stays.
  const size_t offset = 8 + header;
  part.assign(data + offset, data + size);
  part.resize(max_size - offset);
  const size_t mutated = LLVMFuzzerMutate(part.data(), size - offset, part.size());
  std::memcpy(data + offset, part.data(), mutated);
  return offset + mutated;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::write_scratch_file("input.safetensors", data, size);
  try {
    const frontend::Checkpoint checkpoint = frontend::read_checkpoint(path);
    // What a reader's caller relies on: every tensor holds as many values as its shape says.
    for (const auto& [key, tensor] : checkpoint.tensors)
      if (static_cast<int64_t>(tensor.data.size()) != tensor.numel()) __builtin_trap();
    fuzz::note_accepted();
  } catch (const ir::Error& e) {
    fuzz::note_refusal(e);
  }
  return 0;
}
