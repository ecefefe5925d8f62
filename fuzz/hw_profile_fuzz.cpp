// Fuzz target: the hardware-profile reader (runtime/hardware_profile.cpp, models/hw/*.json) on
// any text. A refusal (ir::Error) is the expected answer to a bad profile; anything else is a
// finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/refusal.h"
#include "ir/error.h"
#include "runtime/hardware_profile.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const runtime::HardwareProfile profile = runtime::parse_hardware_profile(text, "fuzz input");
    // What the compiler computes first from an accepted profile.
    if (profile.tiles_per_chip() <= 0) __builtin_trap();
    fuzz::note_accepted();
  } catch (const ir::Error& e) {
    fuzz::note_refusal(e);
  }
  return 0;
}
