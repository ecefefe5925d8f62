// Fuzz target: the safetensors reader (compiler/frontend/safetensors.cpp) on any bytes. A refusal
// (ir::Error) is the expected answer to a bad file; anything else is a finding.
#include <cstddef>
#include <cstdint>

#include "compiler/frontend/checkpoint.h"
#include "fuzz/scratch_file.h"
#include "fuzz/refusal.h"
#include "ir/error.h"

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
