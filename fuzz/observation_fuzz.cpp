// Fuzz target: the observation reader (input/observation.cpp, docs/observation.md) on any JSON
// text, with images main.png (the model's size), wrist.png (smaller: resized) and wrist.ppm
// beside it, then binding an accepted observation as graph inputs with the default vocabulary.
// Each input is read for a 2-view model and a 1-view one. A refusal (ir::Error) is the expected
// answer to a bad observation; anything else is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz/scratch_file.h"
#include "input/default_vocabulary.h"
#include "input/image_io.h"
#include "input/observation.h"
#include "fuzz/refusal.h"
#include "ir/error.h"

namespace {

constexpr int64_t kImageSize = 16;

// The images the observations name, written once into the scratch folder.
void write_images() {
  const std::string& folder = fuzz::scratch_folder();
  input::ObservationSpec big{2, kImageSize, 8};
  input::ObservationSpec small{2, 6, 8};
  const input::Observation a = input::synthetic_observation(big, 1);
  const input::Observation b = input::synthetic_observation(small, 2);
  input::write_png(folder + "/main.png", input::tensor_to_image(a.image_main));
  input::write_png(folder + "/wrist.png", input::tensor_to_image(*b.image_wrist));
  input::write_ppm(folder + "/wrist.ppm", input::tensor_to_image(*a.image_wrist));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool images_written = (write_images(), true);
  (void)images_written;
  static const input::WordPiece tokenizer = input::default_vocabulary();
  const std::string path = fuzz::write_scratch_file("observation.json", data, size);
  for (int64_t views : {2, 1}) {
    const input::ObservationSpec spec{views, kImageSize, 8};
    try {
      const input::Observation observation = input::load_observation(path, spec);
      const ir::Inputs inputs = input::bind_observation(observation, tokenizer, spec, 21);
      if (inputs.at("image_main").numel() != 3 * kImageSize * kImageSize) __builtin_trap();
      fuzz::note_accepted();
    } catch (const ir::Error& e) {
      fuzz::note_refusal(e);
    }
  }
  return 0;
}
