// Fuzz target: the camera-image reader (input/image_io.cpp: PNG through libpng, binary PPM) on
// any bytes, then what an accepted image goes through: the [3, H, W] tensor and the resize to the
// model's image size. A refusal (ir::Error) is the expected answer to a bad file; anything else
// is a finding.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "input/image_io.h"
#include "input/image_resize.h"
#include "fuzz/refusal.h"
#include "ir/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const input::RgbImage image = input::decode_image(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz input");
    input::check_image(image, "fuzz input");
    const ir::Tensor chw = input::image_to_tensor(image);
    const ir::Tensor resized = input::resize_bilinear(chw, 5, 7);
    if (resized.data.size() != 3 * 5 * 7) __builtin_trap();
    fuzz::note_accepted();
  } catch (const ir::Error& e) {
    fuzz::note_refusal(e);
  }
  return 0;
}
