#include "input/png_codec.h"

#include <png.h>

#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "ir/error.h"

// libpng reports errors by longjmp. So that a jump never skips a C++ destructor, the functions
// holding a setjmp point keep only trivially destructible locals after it, and the libpng
// callbacks below never let a C++ exception escape into libpng's C frames.

namespace input {
namespace {

// Deflate's best compression: 1032 bytes out per byte in (RFC 1951: a 258-byte match coded in
// 2 bits).
constexpr uint64_t kMaxDeflateRatio = 1032;

struct PngReader {
  std::string_view bytes;
  size_t position = 0;
  char message[640] = "";  // room for an error and the warning that explains it
  char warning[256] = "";  // libpng often explains an error in the warning just before it
};

struct PngWriter {
  std::string* out = nullptr;
  char message[256] = "";
};

template <size_t N>
void set_message(char (&message)[N], const char* text) {
  std::snprintf(message, sizeof message, "%s", text);
}

void read_bytes(png_structp png, png_bytep out, size_t count) {
  auto* reader = static_cast<PngReader*>(png_get_io_ptr(png));
  if (count > reader->bytes.size() - reader->position) png_error(png, "the file ends early (truncated)");
  std::memcpy(out, reader->bytes.data() + reader->position, count);
  reader->position += count;
}

void read_error(png_structp png, png_const_charp message) {
  auto* reader = static_cast<PngReader*>(png_get_error_ptr(png));
  if (reader->message[0] == '\0') {
    if (reader->warning[0] != '\0')
      std::snprintf(reader->message, sizeof reader->message, "%s (%s)", message, reader->warning);
    else
      set_message(reader->message, message);
  }
  png_longjmp(png, 1);
}

void read_warning(png_structp png, png_const_charp message) {
  set_message(static_cast<PngReader*>(png_get_error_ptr(png))->warning, message);
}

void write_bytes(png_structp png, png_bytep data, size_t count) {
  auto* writer = static_cast<PngWriter*>(png_get_io_ptr(png));
  bool failed = false;
  try {
    writer->out->append(reinterpret_cast<const char*>(data), count);
  } catch (...) {
    failed = true;
  }
  if (failed) png_error(png, "out of memory");
}

void flush_bytes(png_structp) {}

void write_error(png_structp png, png_const_charp message) {
  auto* writer = static_cast<PngWriter*>(png_get_error_ptr(png));
  set_message(writer->message, message);
  png_longjmp(png, 1);
}

void ignore_warning(png_structp, png_const_charp) {}

struct ReadHandles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~ReadHandles() { png_destroy_read_struct(&png, info ? &info : nullptr, nullptr); }
};

struct WriteHandles {
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~WriteHandles() { png_destroy_write_struct(&png, info ? &info : nullptr); }
};

// Decodes into `image`; false with reader.message set on any failure.
bool run_decoder(PngReader& reader, RgbImage& image) {
  ReadHandles h;
  h.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &reader, read_error, read_warning);
  if (h.png) h.info = png_create_info_struct(h.png);
  if (!h.png || !h.info) {
    set_message(reader.message, "libpng could not allocate its reader");
    return false;
  }
  if (setjmp(png_jmpbuf(h.png))) return false;
  png_set_read_fn(h.png, &reader, read_bytes);
  png_set_user_limits(h.png, kMaxImageSidePixels, kMaxImageSidePixels);
  png_read_info(h.png, h.info);

  const png_uint_32 width = png_get_image_width(h.png, h.info);
  const png_uint_32 height = png_get_image_height(h.png, h.info);
  const int bit_depth = png_get_bit_depth(h.png, h.info);
  const int color_type = png_get_color_type(h.png, h.info);
  if (bit_depth == 16) {
    set_message(reader.message, "16-bit samples; only 8-bit PNGs are read (save the image with 8 bits per channel)");
    return false;
  }
  if (bit_depth < 8 && color_type != PNG_COLOR_TYPE_PALETTE) {
    std::snprintf(reader.message, sizeof reader.message,
                  "%d-bit grey samples; only 8-bit PNGs are read (save the image with 8 bits per channel)",
                  bit_depth);
    return false;
  }
  if (int64_t{width} * int64_t{height} > kMaxImagePixels) {
    std::snprintf(reader.message, sizeof reader.message, "%ux%u pixels is more than the limit of %lld",
                  width, height, static_cast<long long>(kMaxImagePixels));
    return false;
  }
  // Deflate packs at most 1032 bytes into one (a 258-byte match in 2 bits), so the file must
  // hold at least rows x (filter byte + row bytes) / 1032 bytes: a short file declaring a large
  // image is refused here, before its pixels are allocated.
  const uint64_t raw_bytes = uint64_t{height} * (uint64_t{png_get_rowbytes(h.png, h.info)} + 1);
  if (raw_bytes > kMaxDeflateRatio * uint64_t{reader.bytes.size()}) {
    std::snprintf(reader.message, sizeof reader.message,
                  "%ux%u pixels need at least %llu bytes of compressed pixel data, but the file has "
                  "%zu bytes (truncated or corrupt)",
                  width, height,
                  static_cast<unsigned long long>((raw_bytes + kMaxDeflateRatio - 1) / kMaxDeflateRatio),
                  reader.bytes.size());
    return false;
  }
  if (color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(h.png);
  if (color_type == PNG_COLOR_TYPE_GRAY || color_type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(h.png);
  if (color_type & PNG_COLOR_MASK_ALPHA) png_set_strip_alpha(h.png);
  const int passes = png_set_interlace_handling(h.png);
  png_read_update_info(h.png, h.info);
  if (png_get_rowbytes(h.png, h.info) != size_t{width} * 3) {
    set_message(reader.message, "libpng did not convert the rows to 8-bit RGB");
    return false;
  }

  image.width = width;
  image.height = height;
  image.rgb.assign(size_t{width} * height * 3, 0);
  for (int pass = 0; pass < passes; ++pass)
    for (png_uint_32 y = 0; y < height; ++y) png_read_row(h.png, image.rgb.data() + size_t{y} * width * 3, nullptr);
  png_read_end(h.png, nullptr);
  return true;
}

// Encodes `rows` (prepared by the caller, one pointer per row); false with writer.message set.
bool run_encoder(PngWriter& writer, const PngSamples& s, png_bytep* rows) {
  WriteHandles h;
  h.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &writer, write_error, ignore_warning);
  if (h.png) h.info = png_create_info_struct(h.png);
  if (!h.png || !h.info) {
    set_message(writer.message, "libpng could not allocate its writer");
    return false;
  }
  if (setjmp(png_jmpbuf(h.png))) return false;
  static constexpr int kColorTypes[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                        PNG_COLOR_TYPE_RGB_ALPHA};
  png_set_write_fn(h.png, &writer, write_bytes, flush_bytes);
  png_set_IHDR(h.png, h.info, static_cast<png_uint_32>(s.width), static_cast<png_uint_32>(s.height), s.bit_depth,
               kColorTypes[s.channels - 1], s.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(h.png, h.info);
  png_write_image(h.png, rows);  // handles the Adam7 passes itself
  png_write_end(h.png, nullptr);
  return true;
}

}  // namespace

std::string encode_png(const PngSamples& s) {
  if (s.width <= 0 || s.height <= 0 || s.width > kMaxImageSidePixels || s.height > kMaxImageSidePixels)
    throw ir::Error("cannot encode a " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                    " PNG: sides must be 1.." + std::to_string(kMaxImageSidePixels));
  if (s.channels < 1 || s.channels > 4 || (s.bit_depth != 8 && s.bit_depth != 16))
    throw ir::Error("cannot encode a PNG with " + std::to_string(s.channels) + " channels of " +
                    std::to_string(s.bit_depth) + " bits: channels are 1..4, bits 8 or 16");
  const size_t row_bytes = static_cast<size_t>(s.width) * static_cast<size_t>(s.channels * s.bit_depth / 8);
  if (s.samples.size() != row_bytes * static_cast<size_t>(s.height))
    throw ir::Error("cannot encode a PNG from " + std::to_string(s.samples.size()) + " bytes: " +
                    std::to_string(row_bytes * static_cast<size_t>(s.height)) + " expected");
  std::vector<png_bytep> rows(static_cast<size_t>(s.height));
  for (size_t y = 0; y < rows.size(); ++y) rows[y] = const_cast<png_bytep>(s.samples.data() + y * row_bytes);
  std::string out;
  out.reserve(s.samples.size() / 2 + 1024);
  PngWriter writer;
  writer.out = &out;
  if (!run_encoder(writer, s, rows.data())) throw ir::Error(std::string("PNG encoding failed: ") + writer.message);
  return out;
}

std::string encode_png(const RgbImage& image) {
  check_image(image, "the image to encode");
  PngSamples s;
  s.width = image.width;
  s.height = image.height;
  s.channels = 3;
  s.samples = image.rgb;
  return encode_png(s);
}

RgbImage decode_png(std::string_view bytes, const std::string& origin) {
  PngReader reader;
  reader.bytes = bytes;
  RgbImage image;
  if (!run_decoder(reader, image))
    throw ir::Error("cannot read the PNG image '" + origin + "': " + reader.message);
  return image;
}

}  // namespace input
