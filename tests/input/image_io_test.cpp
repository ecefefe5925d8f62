#include "input/image_io.h"

#include <gtest/gtest.h>

#include <png.h>
#include <zlib.h>

#include <csetjmp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <string>

#include "input/png_codec.h"
#include "ir/error.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

using testing_helpers::message_of;
using testing_helpers::contains;
using input::RgbImage;

RgbImage random_image(int64_t width, int64_t height, uint32_t seed) {
  std::mt19937 engine(seed);
  RgbImage image;
  image.width = width;
  image.height = height;
  image.rgb.resize(static_cast<size_t>(width * height * 3));
  for (auto& v : image.rgb) v = static_cast<uint8_t>(engine() & 0xFF);
  return image;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
}

TEST(ImageIo, PngRoundTripKeepsEveryPixel) {
  const std::string dir = testing_paths::temp_dir("image-io");
  const RgbImage image = random_image(37, 23, 1);
  input::write_png(dir + "/a.png", image);
  const RgbImage back = input::read_image(dir + "/a.png");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 23);
  EXPECT_EQ(back.rgb, image.rgb);
}

TEST(ImageIo, PpmRoundTripKeepsEveryPixel) {
  const std::string dir = testing_paths::temp_dir("image-io");
  const RgbImage image = random_image(5, 11, 2);
  input::write_ppm(dir + "/a.ppm", image);
  const RgbImage back = input::read_image(dir + "/a.ppm");
  EXPECT_EQ(back.width, 5);
  EXPECT_EQ(back.height, 11);
  EXPECT_EQ(back.rgb, image.rgb);
}

TEST(ImageIo, TwoByTwoImageBecomesChwPixelsOver255) {
  // Pixels (x, y): (0,0) = 0 10 20, (1,0) = 30 40 50, (0,1) = 60 70 80, (1,1) = 255 128 1.
  const std::string ppm = std::string("P6\n# a comment\n2 2\n255\n") +
                          std::string("\x00\x0a\x14\x1e\x28\x32\x3c\x46\x50\xff\x80\x01", 12);
  const ir::Tensor t = input::image_to_tensor(input::decode_ppm(ppm, "2x2"));
  ASSERT_EQ(t.shape, (ir::Shape{3, 2, 2}));
  const int levels[3][2][2] = {{{0, 30}, {60, 255}}, {{10, 40}, {70, 128}}, {{20, 50}, {80, 1}}};
  for (int c = 0; c < 3; ++c)
    for (int y = 0; y < 2; ++y)
      for (int x = 0; x < 2; ++x)
        EXPECT_EQ(t.data[static_cast<size_t>((c * 2 + y) * 2 + x)], static_cast<float>(levels[c][y][x]) / 255.0f)
            << c << " " << y << " " << x;
  EXPECT_EQ(t.dtype, ir::DType::f32);
}

TEST(ImageIo, TensorToImageInvertsImageToTensor) {
  const RgbImage image = random_image(9, 4, 3);
  EXPECT_EQ(input::tensor_to_image(input::image_to_tensor(image)).rgb, image.rgb);
}

TEST(ImageIo, TensorToImageClampsAndRounds) {
  ir::Tensor t = ir::make_tensor({3, 1, 2});
  t.data = {-0.5, 2.0, 0.5, 1.0 / 255.0 * 0.49, 0.2, 0.8};
  // channel planes (r0 r1)(g0 g1)(b0 b1) -> pixels interleaved r0 g0 b0 r1 g1 b1
  EXPECT_EQ(input::tensor_to_image(t).rgb, (std::vector<uint8_t>{0, 128, 51, 255, 0, 204}));
  EXPECT_THROW(input::tensor_to_image(ir::make_tensor({1, 2, 2})), ir::Error);
}

// PNG layouts other than 8-bit RGB, built with the general encoder.
input::PngSamples samples(int channels, int bit_depth, int64_t width, int64_t height) {
  input::PngSamples s;
  s.width = width;
  s.height = height;
  s.channels = channels;
  s.bit_depth = bit_depth;
  s.samples.resize(static_cast<size_t>(width * height * channels * bit_depth / 8));
  for (size_t i = 0; i < s.samples.size(); ++i) s.samples[i] = static_cast<uint8_t>(i * 37 + 11);
  return s;
}

TEST(ImageIo, RgbaPngDropsAlphaWithoutCompositing) {
  const input::PngSamples s = samples(4, 8, 6, 5);
  const RgbImage image = input::decode_png(input::encode_png(s), "rgba");
  ASSERT_EQ(image.rgb.size(), 6u * 5u * 3u);
  for (size_t p = 0; p < 30; ++p)
    for (size_t c = 0; c < 3; ++c) EXPECT_EQ(image.rgb[p * 3 + c], s.samples[p * 4 + c]) << p;
}

TEST(ImageIo, GreyPngIsReplicatedToThreeChannels) {
  for (int channels : {1, 2}) {
    const input::PngSamples s = samples(channels, 8, 7, 3);
    const RgbImage image = input::decode_png(input::encode_png(s), "grey");
    ASSERT_EQ(image.rgb.size(), 7u * 3u * 3u);
    for (size_t p = 0; p < 21; ++p)
      for (size_t c = 0; c < 3; ++c)
        EXPECT_EQ(image.rgb[p * 3 + c], s.samples[p * static_cast<size_t>(channels)]) << channels << " " << p;
  }
}

TEST(ImageIo, InterlacedPngReadsLikeTheNonInterlacedOne) {
  input::PngSamples s = samples(3, 8, 13, 9);
  const RgbImage plain = input::decode_png(input::encode_png(s), "plain");
  s.interlaced = true;
  const RgbImage adam7 = input::decode_png(input::encode_png(s), "adam7");
  EXPECT_EQ(adam7.rgb, plain.rgb);
  EXPECT_EQ(plain.rgb, s.samples);
}

// A palette PNG written with libpng directly (the project's encoder writes no palettes).
std::string palette_png(const std::vector<uint8_t>& indices, int64_t width, int64_t height) {
  struct Out {
    std::string bytes;
  } out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    return "";
  }
  png_set_write_fn(
      png, &out,
      [](png_structp p, png_bytep data, size_t n) {
        static_cast<Out*>(png_get_io_ptr(p))->bytes.append(reinterpret_cast<char*>(data), n);
      },
      nullptr);
  png_color palette[4] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), 8, PNG_COLOR_TYPE_PALETTE,
               PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_set_PLTE(png, info, palette, 4);
  png_write_info(png, info);
  for (int64_t y = 0; y < height; ++y)
    png_write_row(png, const_cast<png_bytep>(indices.data() + y * width));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return out.bytes;
}

TEST(ImageIo, PalettePngIsExpandedToRgb) {
  const std::vector<uint8_t> indices{0, 1, 2, 3, 3, 2};
  const RgbImage image = input::decode_png(palette_png(indices, 3, 2), "palette");
  EXPECT_EQ(image.rgb, (std::vector<uint8_t>{255, 0, 0, 0, 255, 0, 0, 0, 255, 10, 20, 30, 10, 20, 30, 0, 0, 255}));
}

TEST(ImageIo, SixteenBitPngIsRefusedNamingTheBitDepth) {
  const std::string dir = testing_paths::temp_dir("image-io");
  write_bytes(dir + "/deep.png", input::encode_png(samples(3, 16, 4, 4)));
  const std::string message = message_of([&] { input::read_image(dir + "/deep.png"); });
  EXPECT_TRUE(contains(message, dir + "/deep.png")) << message;
  EXPECT_TRUE(contains(message, "16-bit")) << message;
}

TEST(ImageIo, MissingFileIsReportedByName) {
  const std::string path = testing_paths::temp_dir("image-io") + "/absent.png";
  const std::string message = message_of([&] { input::read_image(path); });
  EXPECT_TRUE(contains(message, path)) << message;
}

TEST(ImageIo, DeviceOrFolderNamedAsAnImageIsRefusedWithoutReadingIt) {
  // /dev/zero would be read without end; a folder cannot be read.
  const std::string device = message_of([] { input::read_image("/dev/zero"); });
  EXPECT_TRUE(contains(device, "'/dev/zero'")) << device;
  EXPECT_TRUE(contains(device, "not a regular file")) << device;
  const std::string dir = testing_paths::temp_dir("image-io");
  EXPECT_TRUE(contains(message_of([&] { input::read_image(dir); }), "not a regular file"));
}

TEST(ImageIo, FileLargerThanAnyImageWithinTheLimitsIsRefusedBeforeReading) {
  const std::string path = testing_paths::temp_dir("image-io") + "/huge.png";
  write_bytes(path, "");
  // Sparse: no disk space is taken, and the reader must not read it.
  std::filesystem::resize_file(path, static_cast<std::uintmax_t>(input::kMaxImageFileBytes) + 1);
  const std::string message = message_of([&] { input::read_image(path); });
  std::filesystem::remove(path);
  EXPECT_TRUE(contains(message, path)) << message;
  EXPECT_TRUE(contains(message, "more than any image within the limits needs")) << message;
}

TEST(ImageIo, FileThatIsNeitherPngNorPpmIsRefused) {
  const std::string dir = testing_paths::temp_dir("image-io");
  write_bytes(dir + "/notes.png", "GIF89a this is not a supported image");
  const std::string message = message_of([&] { input::read_image(dir + "/notes.png"); });
  EXPECT_TRUE(contains(message, dir + "/notes.png")) << message;
  EXPECT_TRUE(contains(message, "neither a PNG nor")) << message;
  write_bytes(dir + "/empty.ppm", "");
  EXPECT_TRUE(contains(message_of([&] { input::read_image(dir + "/empty.ppm"); }), "empty"));
}

TEST(ImageIo, PpmOtherThanBinary8BitRgbIsRefused) {
  EXPECT_TRUE(contains(message_of([] { input::decode_ppm("P3\n1 1\n255\n0 0 0\n", "ascii.ppm"); }), "P3"));
  EXPECT_TRUE(contains(message_of([] { input::decode_ppm("P5\n1 1\n255\n\x01", "grey.ppm"); }), "P5"));
  EXPECT_TRUE(contains(message_of([] { input::decode_ppm("P6\n1 1\n65535\n\x01\x02\x03\x04\x05\x06", "deep.ppm"); }),
                       "maxval 65535"));
  EXPECT_TRUE(contains(message_of([] { input::decode_ppm("P6\n0 1\n255\n", "empty.ppm"); }), "0x1"));
}

TEST(ImageIo, PpmDeclaringAHugeImageIsRefusedBeforeAllocating) {
  const std::string message = message_of([] { input::decode_ppm("P6\n100000 100000\n255\n", "huge.ppm"); });
  EXPECT_TRUE(contains(message, "huge.ppm")) << message;
  EXPECT_TRUE(contains(message, "limits")) << message;
}

TEST(ImageIo, PngDeclaringAHugeImageIsRefused) {
  std::string png = input::encode_png(random_image(2, 2, 4));
  // Patch the IHDR width (bytes 16..19) to 2^20 and fix the chunk's CRC (bytes 29..32).
  png[16] = 0, png[17] = 0x10, png[18] = 0, png[19] = 0;
  const uint32_t crc = static_cast<uint32_t>(
      crc32(crc32(0, nullptr, 0), reinterpret_cast<const unsigned char*>(png.data() + 12), 17));
  for (int i = 0; i < 4; ++i) png[static_cast<size_t>(29 + i)] = static_cast<char>((crc >> (24 - 8 * i)) & 0xFF);
  const std::string message = message_of([&] { input::decode_png(png, "huge.png"); });
  EXPECT_TRUE(contains(message, "huge.png")) << message;
  EXPECT_TRUE(contains(message, "limit")) << message;
}

TEST(ImageIo, ShortPngDeclaringALargeImageIsRefusedBeforeAllocatingItsPixels) {
  std::string png = input::encode_png(random_image(2, 2, 4));
  // Patch the IHDR to 16384 x 4096 (within the pixel limits, 192 MiB of RGB) and fix its CRC:
  // the file's few bytes cannot hold that many pixels, however well compressed.
  png[16] = 0, png[17] = 0, png[18] = 0x40, png[19] = 0;
  png[20] = 0, png[21] = 0, png[22] = 0x10, png[23] = 0;
  const uint32_t crc = static_cast<uint32_t>(
      crc32(crc32(0, nullptr, 0), reinterpret_cast<const unsigned char*>(png.data() + 12), 17));
  for (int i = 0; i < 4; ++i) png[static_cast<size_t>(29 + i)] = static_cast<char>((crc >> (24 - 8 * i)) & 0xFF);
  const std::string message = message_of([&] { input::decode_png(png, "short.png"); });
  EXPECT_TRUE(contains(message, "short.png")) << message;
  EXPECT_TRUE(contains(message, "16384x4096 pixels need at least")) << message;
  EXPECT_TRUE(contains(message, "truncated or corrupt")) << message;
}

TEST(ImageIo, AllBlackPngCompressedAsFarAsDeflateGoesStillReads) {
  RgbImage black;
  black.width = 1024;
  black.height = 1024;
  black.rgb.assign(1024 * 1024 * 3, 0);
  const RgbImage read = input::decode_png(input::encode_png(black), "black.png");
  EXPECT_EQ(read.rgb, black.rgb);
}

TEST(ImageIo, TruncatedPngAtAnyLengthIsAnErrorNamingTheFile) {
  const std::string png = input::encode_png(random_image(13, 7, 5));
  for (size_t length = 0; length < png.size(); ++length) {
    const std::string message = message_of([&] { input::decode_image(png.substr(0, length), "cut.png"); });
    EXPECT_TRUE(contains(message, "cut.png")) << length << ": " << message;
  }
  EXPECT_TRUE(contains(message_of([&] { input::decode_image(png.substr(0, png.size() - 40), "cut.png"); }),
                       "truncated"));
}

TEST(ImageIo, TruncatedPpmAtAnyLengthIsAnErrorNamingTheFile) {
  const std::string ppm = input::encode_ppm(random_image(4, 3, 6));
  for (size_t length = 0; length < ppm.size(); ++length) {
    const std::string message = message_of([&] { input::decode_image(ppm.substr(0, length), "cut.ppm"); });
    EXPECT_TRUE(contains(message, "cut.ppm")) << length << ": " << message;
  }
  EXPECT_TRUE(contains(message_of([&] { input::decode_image(ppm.substr(0, ppm.size() - 1), "cut.ppm"); }),
                       "truncated"));
}

TEST(ImageIo, CorruptedBytesNeverCrashTheReaders) {
  const std::string png = input::encode_png(random_image(8, 8, 7));
  const std::string ppm = input::encode_ppm(random_image(3, 3, 8));
  for (const std::string* file : {&png, &ppm})
    for (size_t i = 0; i < file->size(); ++i)
      for (unsigned char flip : {0x01, 0x80, 0xFF}) {
        std::string bad = *file;
        bad[i] = static_cast<char>(static_cast<unsigned char>(bad[i]) ^ flip);
        try {
          const RgbImage image = input::decode_image(bad, "bad");
          EXPECT_EQ(image.rgb.size(), static_cast<size_t>(image.width * image.height * 3));
        } catch (const ir::Error&) {
          // refusing is fine; anything else (another exception, a crash) is not
        }
      }
}

TEST(ImageIo, LoadImageTensorResizesToTheModelSize) {
  const std::string dir = testing_paths::temp_dir("image-io");
  input::write_png(dir + "/wide.png", random_image(40, 30, 9));
  const ir::Tensor t = input::load_image_tensor(dir + "/wide.png", 32);
  EXPECT_EQ(t.shape, (ir::Shape{3, 32, 32}));
  input::write_png(dir + "/exact.png", random_image(32, 32, 10));
  EXPECT_EQ(input::load_image_tensor(dir + "/exact.png", 32).data,
            input::image_to_tensor(input::read_image(dir + "/exact.png")).data);
}

}  // namespace
