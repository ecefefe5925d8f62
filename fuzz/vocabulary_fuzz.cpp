// Fuzz target: the WordPiece vocabulary reader (input/wordpiece.cpp, vocab.txt) on any bytes, and
// the tokenizer with an accepted vocabulary on the same bytes as an instruction, so the text
// holds the vocabulary's own pieces. A refusal (ir::Error) is the expected answer to a bad
// vocabulary; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "fuzz/scratch_file.h"
#include "input/wordpiece.h"
#include "fuzz/refusal.h"
#include "ir/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = fuzz::write_scratch_file("vocab.txt", data, size);
  try {
    const input::WordPiece vocabulary = input::WordPiece::load(path);
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    const input::Encoding encoding = vocabulary.encode(text, 16);
    // Every id is the vocabulary's, and the three sequences are N_l long.
    if (encoding.ids.size() != 16 || encoding.attention_mask.size() != 16 ||
        encoding.token_types.size() != 16)
      __builtin_trap();
    for (int64_t id : encoding.ids) (void)vocabulary.token(id);
    fuzz::note_accepted();
  } catch (const ir::Error& e) {
    fuzz::note_refusal(e);
  }
  return 0;
}
