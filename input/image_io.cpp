#include "input/image_io.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "input/image_resize.h"
#include "input/png_codec.h"
#include "ir/atomic_file.h"
#include "ir/error.h"

namespace input {
namespace {

constexpr std::string_view kPngSignature = "\x89PNG\r\n\x1a\n";

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\v' || c == '\f'; }

// Reads the PPM header fields in order: whitespace and '#' comments between them.
class PpmHeader {
 public:
  PpmHeader(std::string_view bytes, const std::string& origin) : bytes_(bytes), origin_(origin) {}

  // The next decimal field; `what` names it in errors.
  int64_t number(const char* what) {
    while (pos_ < bytes_.size() && (is_space(bytes_[pos_]) || bytes_[pos_] == '#')) {
      if (bytes_[pos_] == '#')
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      else
        ++pos_;
    }
    if (pos_ >= bytes_.size()) fail(std::string("the header ends before its ") + what + " (truncated)");
    int64_t value = 0;
    size_t digits = 0;
    while (pos_ < bytes_.size() && bytes_[pos_] >= '0' && bytes_[pos_] <= '9') {
      if (++digits > 9) fail(std::string("the ") + what + " has too many digits");
      value = value * 10 + (bytes_[pos_++] - '0');
    }
    if (digits == 0) fail(std::string("the ") + what + " is not a number");
    return value;
  }

  // The single whitespace byte that ends the header; returns the offset of the pixels.
  size_t end_of_header() {
    if (pos_ >= bytes_.size()) fail("the header ends before the pixel data (truncated)");
    if (!is_space(bytes_[pos_])) fail("the maxval is not followed by whitespace");
    return pos_ + 1;
  }

  [[noreturn]] void fail(const std::string& problem) const {
    throw ir::Error("cannot read the PPM image '" + origin_ + "': " + problem);
  }

 private:
  std::string_view bytes_;
  const std::string& origin_;
  size_t pos_ = 2;  // after the magic number
};

}  // namespace

void check_image(const RgbImage& image, const std::string& origin) {
  if (image.width <= 0 || image.height <= 0 || image.width > kMaxImageSidePixels ||
      image.height > kMaxImageSidePixels || image.width * image.height > kMaxImagePixels)
    throw ir::Error(origin + " is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                    " pixels: sides must be 1.." + std::to_string(kMaxImageSidePixels) + " and at most " +
                    std::to_string(kMaxImagePixels) + " pixels");
  if (image.rgb.size() != static_cast<size_t>(image.width * image.height * 3))
    throw ir::Error(origin + " holds " + std::to_string(image.rgb.size()) + " bytes; " +
                    std::to_string(image.width) + "x" + std::to_string(image.height) + " RGB needs " +
                    std::to_string(image.width * image.height * 3));
}

RgbImage decode_ppm(std::string_view bytes, const std::string& origin) {
  PpmHeader header(bytes, origin);
  if (bytes.size() < 2 || bytes[0] != 'P') header.fail("not a PPM file (it does not start with 'P6')");
  if (bytes[1] != '6')
    header.fail(std::string("PPM type P") + bytes[1] + " is not read; only binary RGB (P6) is");
  RgbImage image;
  image.width = header.number("width");
  image.height = header.number("height");
  const int64_t maxval = header.number("maxval");
  const size_t offset = header.end_of_header();
  if (maxval != 255)
    header.fail("maxval " + std::to_string(maxval) + "; only 8-bit PPMs (maxval 255) are read");
  if (image.width <= 0 || image.height <= 0 || image.width > kMaxImageSidePixels ||
      image.height > kMaxImageSidePixels || image.width * image.height > kMaxImagePixels)
    header.fail(std::to_string(image.width) + "x" + std::to_string(image.height) +
                " pixels is outside the limits (sides 1.." + std::to_string(kMaxImageSidePixels) + ")");
  const auto needed = static_cast<size_t>(image.width * image.height * 3);
  if (bytes.size() - offset < needed)
    header.fail("the pixel data has " + std::to_string(bytes.size() - offset) + " of " + std::to_string(needed) +
                " bytes (truncated)");
  image.rgb.assign(bytes.begin() + static_cast<std::ptrdiff_t>(offset),
                   bytes.begin() + static_cast<std::ptrdiff_t>(offset + needed));
  return image;
}

RgbImage decode_image(std::string_view bytes, const std::string& origin) {
  if (bytes.empty()) throw ir::Error("cannot read the image '" + origin + "': the file is empty");
  if (bytes.substr(0, kPngSignature.size()) == kPngSignature) return decode_png(bytes, origin);
  if (bytes.size() >= 2 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '7') return decode_ppm(bytes, origin);
  if (bytes.size() < kPngSignature.size() && kPngSignature.substr(0, bytes.size()) == bytes)
    throw ir::Error("cannot read the image '" + origin + "': the PNG signature is cut short (truncated)");
  throw ir::Error("cannot read the image '" + origin +
                  "': it is neither a PNG nor a binary PPM (P6) file; convert it to PNG");
}

RgbImage read_image(const std::string& path) {
  // Checked before reading: a device, pipe or huge file named as an image (an observation file
  // names its images) would otherwise be read into memory without end.
  std::error_code ec;
  const std::filesystem::file_status status = std::filesystem::status(path, ec);
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw ir::Error("cannot read the image '" + path +
                    "': it is not a regular file (a folder, device or pipe); give a PNG or PPM file");
  const std::uintmax_t file_bytes = std::filesystem::file_size(path, ec);
  if (!ec && file_bytes > static_cast<std::uintmax_t>(kMaxImageFileBytes))
    throw ir::Error("cannot read the image '" + path + "': it has " + std::to_string(file_bytes) +
                    " bytes, more than any image within the limits needs (" +
                    std::to_string(kMaxImageFileBytes) + ", for " + std::to_string(kMaxImagePixels) +
                    " pixels); give a smaller PNG or PPM file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ir::Error("cannot open the image '" + path + "': no such file or not readable");
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ir::Error("reading the image '" + path + "' failed");
  return decode_image(buffer.str(), path);
}

std::string encode_ppm(const RgbImage& image) {
  check_image(image, "the image to encode");
  std::string out = "P6\n" + std::to_string(image.width) + " " + std::to_string(image.height) + "\n255\n";
  out.append(reinterpret_cast<const char*>(image.rgb.data()), image.rgb.size());
  return out;
}

void write_png(const std::string& path, const RgbImage& image) { ir::write_file_atomically(path, encode_png(image)); }

void write_ppm(const std::string& path, const RgbImage& image) { ir::write_file_atomically(path, encode_ppm(image)); }

ir::Tensor image_to_tensor(const RgbImage& image) {
  check_image(image, "the image");
  const int64_t plane = image.width * image.height;
  ir::Tensor t = ir::make_tensor({3, image.height, image.width}, 0.0, ir::DType::f32);
  for (int64_t p = 0; p < plane; ++p)
    for (int64_t c = 0; c < 3; ++c)
      t.data[static_cast<size_t>(c * plane + p)] =
          static_cast<float>(image.rgb[static_cast<size_t>(p * 3 + c)]) / 255.0f;
  return t;
}

RgbImage tensor_to_image(const ir::Tensor& chw) {
  if (chw.shape.size() != 3 || chw.shape[0] != 3)
    throw ir::Error("an image tensor is [3, H, W]; got " + ir::shape_string(chw.shape));
  if (chw.data.size() != static_cast<size_t>(chw.numel()))
    throw ir::Error("the image tensor " + ir::shape_string(chw.shape) + " holds " +
                    std::to_string(chw.data.size()) + " values");
  RgbImage image;
  image.height = chw.shape[1];
  image.width = chw.shape[2];
  const int64_t plane = image.width * image.height;
  image.rgb.resize(static_cast<size_t>(plane * 3));
  for (int64_t p = 0; p < plane; ++p)
    for (int64_t c = 0; c < 3; ++c) {
      const double v = chw.data[static_cast<size_t>(c * plane + p)];
      const double level = std::isnan(v) ? 0.0 : std::clamp(std::round(v * 255.0), 0.0, 255.0);
      image.rgb[static_cast<size_t>(p * 3 + c)] = static_cast<uint8_t>(level);
    }
  check_image(image, "the image tensor");
  return image;
}

ir::Tensor load_image_tensor(const std::string& path, int64_t image_size) {
  if (image_size <= 0) throw ir::Error("image_size must be positive; got " + std::to_string(image_size));
  ir::Tensor t = image_to_tensor(read_image(path));
  if (t.shape[1] != image_size || t.shape[2] != image_size) t = resize_bilinear(t, image_size, image_size);
  return t;
}

}  // namespace input
