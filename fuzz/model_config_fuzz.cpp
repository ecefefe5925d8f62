// Fuzz target: the model-config reader (compiler/frontend/model_config.cpp, models/*.json) on any
// text. A refusal (ir::Error) is the expected answer to a bad config; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "compiler/frontend/model_config.h"
#include "fuzz/refusal.h"
#include "ir/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const frontend::ModelConfig config = frontend::parse_model_config(text, "fuzz input");
    // What every builder derives first from an accepted config.
    if (config.sve && config.visual_tokens() < 0) __builtin_trap();
    fuzz::note_accepted();
  } catch (const ir::Error& e) {
    fuzz::note_refusal(e);
  }
  return 0;
}
