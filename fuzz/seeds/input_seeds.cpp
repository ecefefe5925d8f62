// Seeds of the image, npy and observation targets, from input/'s own writers where it has one
// (encode_png, encode_ppm) and as numpy.save lays the bytes out otherwise.
#include <cstdint>
#include <string>
#include <vector>

#include "fuzz/seeds/seeds.h"
#include "input/image_io.h"
#include "input/png_codec.h"
#include "tests/npy_header.h"

namespace {

using testing_helpers::npy_header;

input::PngSamples samples(int64_t width, int64_t height, int channels, int bit_depth,
                          bool interlaced) {
  input::PngSamples s;
  s.width = width;
  s.height = height;
  s.channels = channels;
  s.bit_depth = bit_depth;
  s.interlaced = interlaced;
  s.samples.resize(static_cast<size_t>(width * height * channels * (bit_depth / 8)));
  for (size_t i = 0; i < s.samples.size(); ++i) s.samples[i] = static_cast<uint8_t>(i * 37 + 11);
  return s;
}

// `count` elements holding 0 or 1 in their least significant byte (small integers, tiny floats).
std::string data_bytes(size_t count, size_t element_bytes, bool big_endian = false) {
  std::string out;
  for (size_t i = 0; i < count; ++i)
    for (size_t k = 0; k < element_bytes; ++k)
      out += static_cast<char>(k == (big_endian ? element_bytes - 1 : 0) ? i % 2 : 0);
  return out;
}

}  // namespace

NEUROTILE_FUZZ_SEEDS(image) {
  fuzz::write_seed(folder, "rgb.png", input::encode_png(samples(5, 3, 3, 8, false)));
  fuzz::write_seed(folder, "grey.png", input::encode_png(samples(4, 4, 1, 8, false)));
  fuzz::write_seed(folder, "grey_alpha.png", input::encode_png(samples(3, 2, 2, 8, false)));
  fuzz::write_seed(folder, "rgba_interlaced.png", input::encode_png(samples(9, 9, 4, 8, true)));
  fuzz::write_seed(folder, "rgb16.png", input::encode_png(samples(2, 2, 3, 16, false)));
  input::RgbImage image;
  image.width = 4;
  image.height = 3;
  image.rgb.resize(4 * 3 * 3);
  for (size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = static_cast<uint8_t>(i * 7);
  fuzz::write_seed(folder, "rgb.ppm", input::encode_ppm(image));
}

NEUROTILE_FUZZ_SEEDS(npy) {
  struct Kind {
    const char* name;
    const char* descr;
    size_t bytes;
  };
  const std::vector<Kind> kinds = {{"bool", "|b1", 1}, {"u1", "|u1", 1}, {"i1", "|i1", 1},
                                   {"i2", "<i2", 2},   {"i4", "<i4", 4}, {"i8", "<i8", 8},
                                   {"f2", "<f2", 2},   {"f4", "<f4", 4}, {"f8", "<f8", 8},
                                   {"f4_big", ">f4", 4}, {"i8_big", ">i8", 8}};
  for (const Kind& k : kinds)
    fuzz::write_seed(folder, std::string(k.name) + ".npy",
                     npy_header(k.descr, "(2, 3)", 1) + data_bytes(6, k.bytes, k.descr[0] == '>'));
  fuzz::write_seed(folder, "scalar.npy", npy_header("<f8", "()", 1) + data_bytes(1, 8));
  fuzz::write_seed(folder, "vector_v2.npy", npy_header("<f4", "(5,)", 2) + data_bytes(5, 4));
  fuzz::write_seed(folder, "empty_v3.npy", npy_header("<i4", "(0, 4)", 3));
  fuzz::write_seed(folder, "spike_train.npy", npy_header("|u1", "(4, 1, 8)", 1) + data_bytes(32, 1));
}

NEUROTILE_FUZZ_SEEDS(observation) {
  // The images fuzz/observation_fuzz.cpp writes beside the file: main.png, wrist.png, wrist.ppm.
  fuzz::write_seed(folder, "two_views.json",
                   R"({"_about": "a comment", "images": {"main": "main.png", "wrist": "wrist.png"},)"
                   R"( "instruction": "put both the alphabet soup and the tomato sauce in the basket",)"
                   R"( "state": [0.12, -0.4, 0.33, 0.0, 1.0, 0.02, -0.02, 0.5]})");
  fuzz::write_seed(folder, "one_view.json",
                   R"({"images": {"main": "main.png"}, "instruction": "Open the DRAWER, then close it!",)"
                   R"( "state": [1, 2, 3, 4, 5, 6, 7, 8]})");
  fuzz::write_seed(folder, "ppm_wrist_unicode.json",
                   R"({"images": {"main": "main.png", "wrist": "wrist.ppm"},)"
                   R"( "instruction": "pick up the caf\u00e9 mug \u4e2d\u6587 na\u00efve", "state": [)"
                   R"(-1e-3, 2.5e2, 0, 0, 0, 0, 0, -1]})");
}
