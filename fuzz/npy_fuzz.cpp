// Fuzz target: the .npy reader (input/npy.cpp) on any bytes. A refusal (ir::Error) is the
// expected answer to a bad file; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "input/npy.h"
#include "fuzz/refusal.h"
#include "ir/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const ir::Tensor array =
        input::parse_npy(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz input");
    // What a reader's caller relies on: the array holds as many values as its shape says.
    if (static_cast<int64_t>(array.data.size()) != array.numel()) __builtin_trap();
    fuzz::note_accepted();
  } catch (const ir::Error& e) {
    fuzz::note_refusal(e);
  }
  return 0;
}
