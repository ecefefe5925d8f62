// Camera images in and out: PNG and binary PPM files, and the float tensor SVE reads.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "ir/tensor.h"

namespace input {

// 8-bit RGB pixels, row-major, channels interleaved: rgb[(y * width + x) * 3 + c].
struct RgbImage {
  int64_t width = 0;
  int64_t height = 0;
  std::vector<uint8_t> rgb;
};

// The largest side and pixel count an image file may declare, so a corrupt header cannot ask for
// gigabytes (a 224 x 224 camera frame is far below).
constexpr int64_t kMaxImageSidePixels = 16384;
constexpr int64_t kMaxImagePixels = int64_t{1} << 26;
// The largest image file read: 5 bytes per pixel of the limit, more than an 8-bit RGBA PNG
// stored without compression (4 bytes a pixel, a filter byte a row, a few bytes a block) or a PPM
// (3 a pixel) holds.
constexpr int64_t kMaxImageFileBytes = 5 * kMaxImagePixels;

// Reads a PNG (8-bit grey, grey+alpha, RGB, RGBA or palette; alpha dropped, grey replicated to
// RGB) or a binary PPM (P6, maxval 255), told apart by the first bytes, not the file name.
// Throws ir::Error naming the file and the problem: missing, not a regular file, larger than
// kMaxImageFileBytes, neither format, truncated, corrupt, 16-bit or 1/2/4-bit grey samples,
// maxval other than 255, too large.
RgbImage read_image(const std::string& path);

// The same from bytes in memory; `origin` names them in errors.
RgbImage decode_image(std::string_view bytes, const std::string& origin);
RgbImage decode_ppm(std::string_view bytes, const std::string& origin);

// "P6\n<width> <height>\n255\n" and the pixels.
std::string encode_ppm(const RgbImage& image);

// Write the image as PNG (8-bit RGB) or PPM, atomically (ir/atomic_file.h).
void write_png(const std::string& path, const RgbImage& image);
void write_ppm(const std::string& path, const RgbImage& image);

// The [3, H, W] row-major tensor of pixel / 255, each value a float32 number
// (float(pixel) / 255.0f, as torch computes it), dtype f32.
ir::Tensor image_to_tensor(const RgbImage& image);

// Back to pixels: round(value * 255) clamped to [0, 255]; exact inverse of image_to_tensor.
// Throws ir::Error unless the tensor is [3, H, W].
RgbImage tensor_to_image(const ir::Tensor& chw);

// read_image + image_to_tensor, then bilinear resizing (input/image_resize.h) to
// image_size x image_size when the file has another size (aspect ratio not kept).
ir::Tensor load_image_tensor(const std::string& path, int64_t image_size);

// Throws ir::Error unless width, height > 0, within the limits above, and rgb holds
// width * height * 3 bytes; `origin` names the image.
void check_image(const RgbImage& image, const std::string& origin);

}  // namespace input
