#include "fuzz/refusal.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace fuzz {
namespace {

bool verbose() {
  static const bool on = [] {
    const char* value = std::getenv("NEUROTILE_FUZZ_REFUSALS");
    return value != nullptr && std::strcmp(value, "1") == 0;
  }();
  return on;
}

}  // namespace

void note_refusal(const std::exception& refusal) {
  if (verbose()) std::printf("  refused: %s\n", refusal.what());
}

void note_accepted() {
  if (verbose()) std::printf("  accepted\n");
}

}  // namespace fuzz
