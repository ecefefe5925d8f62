// Seeds of the hw_profile, model_config and vocabulary targets: the project's own files as built
// into the binary (models/hw/*.json, models/*.json, models/vocab/neurotile-vocab.txt), plus the
// smallest vocabulary the tokenizer accepts.
#include <string>

#include "embedded_files.h"
#include "fuzz/seeds/seeds.h"

namespace {

// Writes every embedded file whose path starts with `prefix` and ends with `suffix`, with no
// further '/' between, under its base name.
void write_embedded(const std::string& folder, const std::string& prefix, const std::string& suffix) {
  for (const embedded::File& file : embedded::files()) {
    const std::string& p = file.path;
    if (p.size() < prefix.size() + suffix.size() || p.rfind(prefix, 0) != 0 ||
        p.compare(p.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const std::string base = p.substr(prefix.size());
    if (base.find('/') != std::string::npos) continue;
    fuzz::write_seed(folder, base, file.content);
  }
}

}  // namespace

NEUROTILE_FUZZ_SEEDS(hw_profile) { write_embedded(folder, "models/hw/", ".json"); }

NEUROTILE_FUZZ_SEEDS(model_config) { write_embedded(folder, "models/", ".json"); }

NEUROTILE_FUZZ_SEEDS(vocabulary) {
  write_embedded(folder, "models/vocab/", ".txt");
  fuzz::write_seed(folder, "specials_only.txt", "[PAD]\n[UNK]\n[CLS]\n[SEP]\n");
  fuzz::write_seed(folder, "bom_crlf_pieces.txt",
                   "\xEF\xBB\xBF[PAD]\r\n[UNK]\r\n[CLS]\r\n[SEP]\r\npick\r\n##ed\r\nup\r\n"
                   "the\r\nbowl\r\n##s\r\n\xC3\xA9t\xC3\xA9\r\n\xE4\xB8\xAD\r\n,\r\n");
}
