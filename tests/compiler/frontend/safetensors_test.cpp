#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>

#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"
#include "tests/test_paths.h"

namespace {

namespace fs = std::filesystem;
using frontend::read_safetensors;
using frontend::write_safetensors;

constexpr double kInf = std::numeric_limits<double>::infinity();
const double kNaN = std::nan("");

std::string le64(uint64_t v) {
  std::string s(8, '\0');
  for (int i = 0; i < 8; ++i) s[i] = static_cast<char>(v >> (8 * i));
  return s;
}

std::string with_length(const std::string& header, const std::string& data = "") {
  return le64(header.size()) + header + data;
}

// Removes the file first: ext4 flushes a file rewritten in place through O_TRUNC to disk on close,
// which would make the many small rewrites below slow.
void write_bytes(const std::string& path, const std::string& bytes) {
  std::error_code ignored;
  fs::remove(path, ignored);
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

uint64_t double_bits(double d) {
  uint64_t b;
  std::memcpy(&b, &d, sizeof b);
  return b;
}

// Same value, bit for bit (so -0 differs from 0), except that any NaN equals any NaN.
::testing::AssertionResult same_value(double expected, double got) {
  if (std::isnan(expected) ? std::isnan(got) : double_bits(expected) == double_bits(got))
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << std::hexfloat << "expected " << expected << ", got " << got;
}

ir::Tensor tensor(ir::Shape shape, std::vector<double> data, ir::DType dtype = ir::DType::f32) {
  ir::Tensor t;
  t.shape = std::move(shape);
  t.data = std::move(data);
  t.dtype = dtype;
  return t;
}

// One header entry, as hand-built JSON text.
std::string entry(const std::string& key, const std::string& dtype, const std::string& shape,
                  uint64_t begin, uint64_t end) {
  return "\"" + key + "\":{\"dtype\":\"" + dtype + "\",\"shape\":" + shape + ",\"data_offsets\":[" +
         std::to_string(begin) + "," + std::to_string(end) + "]}";
}

class SafetensorsTest : public ::testing::Test {
 protected:
  void SetUp() override { dir_ = testing_paths::temp_dir("safetensors"); }
  void TearDown() override {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  std::string file(const std::string& name) const { return (fs::path(dir_) / name).string(); }

  // Writes `bytes` and expects reading them to throw ir::Error whose message contains every
  // fragment (and the file's path).
  void expect_read_error(const std::string& bytes, std::initializer_list<std::string> fragments) {
    const std::string path = file("bad.safetensors");
    write_bytes(path, bytes);
    try {
      read_safetensors(path);
      ADD_FAILURE() << "no error for a file with header: " << bytes.substr(std::min<size_t>(8, bytes.size()));
    } catch (const ir::Error& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(path), std::string::npos) << message;
      for (const std::string& f : fragments)
        EXPECT_NE(message.find(f), std::string::npos) << "'" << f << "' not in: " << message;
    }
  }

  std::string dir_;
};

std::map<std::string, ir::Tensor> every_dtype_tensors() {
  using ir::DType;
  const double f32_max = std::numeric_limits<float>::max();
  const double f32_denorm = std::numeric_limits<float>::denorm_min();
  return {
      {"f64", tensor({2, 4},
                     {0.1, -0.0, std::numeric_limits<double>::max(),
                      std::numeric_limits<double>::denorm_min(), kInf, -kInf, kNaN, -1.0 / 3},
                     DType::f64)},
      {"f32", tensor({7}, {static_cast<float>(0.1), -0.0, f32_max, f32_denorm, kInf, -kInf, kNaN},
                     DType::f32)},
      {"f16", tensor({3, 4},
                     {65504.0, -65504.0, std::ldexp(1.0, -24), std::ldexp(1023.0, -24),
                      std::ldexp(1.0, -14), 1 + std::ldexp(1.0, -10), -0.0, 0.0, kInf, -kInf,
                      kNaN, -std::ldexp(1.0, -24)},
                     DType::f16)},
      {"bf16", tensor({2, 2, 2},
                      {std::ldexp(255.0, 120), std::ldexp(1.0, -133), std::ldexp(127.0, -133),
                       1 + std::ldexp(1.0, -7), -0.0, kInf, -kInf, kNaN},
                      DType::bf16)},
      {"i64", tensor({5},
                     {-9223372036854775808.0, std::ldexp(1.0, 53), -std::ldexp(1.0, 53),
                      std::ldexp(1.0, 62), 0},
                     DType::i64)},
      {"i32", tensor({3}, {-2147483648.0, 2147483647.0, -1}, DType::i32)},
      {"i8", tensor({3}, {-128, 127, 0}, DType::i8)},
      {"u8", tensor({3}, {0, 255, 17}, DType::u8)},
      {"scalar", tensor({}, {42.5}, DType::f64)},
      {"empty", tensor({0, 3}, {}, DType::f16)},
  };
}

TEST_F(SafetensorsTest, RoundTripKeepsEveryDtypeShapeAndValueExactly) {
  const auto written = every_dtype_tensors();
  write_safetensors(file("all.safetensors"), written);
  const frontend::Checkpoint read = read_safetensors(file("all.safetensors"));
  EXPECT_EQ(read.path, file("all.safetensors"));
  ASSERT_EQ(read.tensors.size(), written.size());
  for (const auto& [key, t] : written) {
    SCOPED_TRACE(key);
    ASSERT_TRUE(read.tensors.count(key));
    const ir::Tensor& r = read.tensors.at(key);
    EXPECT_EQ(r.dtype, t.dtype);
    EXPECT_EQ(r.shape, t.shape);
    ASSERT_EQ(r.data.size(), t.data.size());
    for (size_t i = 0; i < t.data.size(); ++i) EXPECT_TRUE(same_value(t.data[i], r.data[i])) << i;
  }
}

TEST_F(SafetensorsTest, WriterRoundsDoublesToTheStorageDtypeToNearestEven) {
  const double tie_f16 = 1 + std::ldexp(1.0, -11);        // halfway between 1 and 1 + 2^-10
  const double tie_up_f16 = 1 + std::ldexp(3.0, -11);     // halfway between 1+2^-10 and 1+2^-9
  const double tie_bf16 = 1 + std::ldexp(1.0, -8);
  write_safetensors(file("r.safetensors"),
                    {{"h", tensor({3}, {tie_f16, tie_up_f16, 0.1}, ir::DType::f16)},
                     {"b", tensor({1}, {tie_bf16}, ir::DType::bf16)},
                     {"f", tensor({1}, {0.1}, ir::DType::f32)}});
  const auto read = read_safetensors(file("r.safetensors"));
  EXPECT_EQ(read.tensors.at("h").data[0], 1.0);
  EXPECT_EQ(read.tensors.at("h").data[1], 1 + std::ldexp(1.0, -9));
  EXPECT_EQ(read.tensors.at("h").data[2], std::ldexp(1638.0, -14));  // 0.1 -> 0x2E66
  EXPECT_EQ(read.tensors.at("b").data[0], 1.0);
  EXPECT_EQ(read.tensors.at("f").data[0], static_cast<double>(0.1f));
}

void expect_write_error(const std::string& path, const std::map<std::string, ir::Tensor>& tensors,
                        std::initializer_list<std::string> fragments) {
  try {
    write_safetensors(path, tensors);
    ADD_FAILURE() << "no error writing " << path;
  } catch (const ir::Error& e) {
    for (const std::string& f : fragments)
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << "'" << f << "' not in: " << e.what();
  }
}

TEST_F(SafetensorsTest, WriterRejectsNonIntegralValuesForIntegerDtypesNamingTheKeyAndIndex) {
  expect_write_error(file("w.safetensors"),
                     {{"layer.index", tensor({3}, {1, 2, 2.5}, ir::DType::i32)}},
                     {"layer.index", "I32", "2.5", "flat index 2", "not an integer"});
  expect_write_error(file("w.safetensors"), {{"ids", tensor({1}, {kNaN}, ir::DType::i64)}},
                     {"ids", "not an integer"});
}

TEST_F(SafetensorsTest, WriterRejectsValuesOutsideTheIntegerRangeNamingTheKey) {
  expect_write_error(file("w.safetensors"), {{"mask", tensor({2}, {0, 256}, ir::DType::u8)}},
                     {"mask", "256", "U8 range [0, 255]"});
  expect_write_error(file("w.safetensors"), {{"small", tensor({1}, {-129}, ir::DType::i8)}},
                     {"small", "I8 range"});
  expect_write_error(file("w.safetensors"),
                     {{"count", tensor({1}, {2147483648.0}, ir::DType::i32)}}, {"count", "I32 range"});
}

TEST_F(SafetensorsTest, WriterRejectsFiniteValuesTooLargeForTheFloatDtype) {
  expect_write_error(file("w.safetensors"), {{"w", tensor({1}, {70000}, ir::DType::f16)}},
                     {"'w'", "70000", "65504", "store the tensor as F32"});
}

TEST_F(SafetensorsTest, WriterRejectsAValueCountThatDoesNotMatchTheShape) {
  expect_write_error(file("w.safetensors"), {{"w", tensor({2, 3}, {1, 2, 3})}},
                     {"'w'", "[2, 3]", "6 values", "holds 3"});
}

TEST_F(SafetensorsTest, WriterRejectsTheReservedMetadataKeyAsATensorName) {
  expect_write_error(file("w.safetensors"), {{"__metadata__", tensor({1}, {1})}},
                     {"__metadata__", "reserved"});
}

TEST_F(SafetensorsTest, FailedWriteLeavesNoFileAndNoTemporaryFileBehind) {
  const std::string path = file("out.safetensors");
  // The bad value comes last in key order, after earlier tensors were already streamed out.
  const std::map<std::string, ir::Tensor> bad = {
      {"a", tensor({1000}, std::vector<double>(1000, 1.0))},
      {"z", tensor({2}, {1, 0.5}, ir::DType::i8)}};
  EXPECT_THROW(write_safetensors(path, bad), ir::Error);
  EXPECT_TRUE(fs::is_empty(dir_)) << "left behind: " << fs::directory_iterator(dir_)->path();

  write_safetensors(path, {{"a", tensor({1}, {3})}});
  const std::string before = read_bytes(path);
  EXPECT_THROW(write_safetensors(path, bad), ir::Error);
  EXPECT_EQ(read_bytes(path), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_), fs::directory_iterator()), 1);
}

TEST_F(SafetensorsTest, SameTensorsGiveTheSameBytesWithKeysSortedAndTheHeaderSpacePaddedTo8) {
  std::map<std::string, ir::Tensor> tensors = {
      {"b.weight", tensor({2}, {1, 2})},
      {"a.bias", tensor({1}, {3}, ir::DType::f64)},
      {"c", tensor({3}, {1, 2, 3}, ir::DType::u8)}};
  const std::map<std::string, std::string> metadata = {{"format", "pt"}, {"a", "b"}};
  write_safetensors(file("one.safetensors"), tensors, metadata);
  write_safetensors(file("two.safetensors"), tensors, metadata);
  const std::string bytes = read_bytes(file("one.safetensors"));
  EXPECT_EQ(bytes, read_bytes(file("two.safetensors")));

  uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[i]);
  EXPECT_EQ(n % 8, 0u);
  const std::string header = bytes.substr(8, n);
  const size_t json_end = header.find_last_of('}') + 1;
  EXPECT_LT(header.size() - json_end, 8u);
  EXPECT_EQ(header.substr(json_end), std::string(header.size() - json_end, ' '));

  const auto parsed = nlohmann::ordered_json::parse(header);
  std::vector<std::string> order;
  for (const auto& item : parsed.items()) order.push_back(item.key());
  EXPECT_EQ(order, (std::vector<std::string>{"__metadata__", "a.bias", "b.weight", "c"}));
  EXPECT_EQ(parsed["a.bias"]["data_offsets"], nlohmann::json::parse("[0, 8]"));
  EXPECT_EQ(parsed["b.weight"]["data_offsets"], nlohmann::json::parse("[8, 16]"));
  EXPECT_EQ(parsed["c"]["data_offsets"], nlohmann::json::parse("[16, 19]"));
  EXPECT_EQ(bytes.size(), 8 + n + 19);
}

TEST_F(SafetensorsTest, EmptyTensorSetIsTheBracePairPaddedToEightBytes) {
  write_safetensors(file("e.safetensors"), {});
  EXPECT_EQ(read_bytes(file("e.safetensors")), with_length("{}      "));
  const auto read = read_safetensors(file("e.safetensors"));
  EXPECT_TRUE(read.tensors.empty());
  EXPECT_TRUE(read.metadata.empty());
}

TEST_F(SafetensorsTest, MetadataRoundTripsIncludingUnicodeQuotesAndEmptyStrings) {
  const std::map<std::string, std::string> metadata = {
      {"format", "pt"}, {"quote", "say \"hi\"\n\\"}, {"größe", "☃ snow"}, {"empty", ""}};
  write_safetensors(file("m.safetensors"), {{"w", tensor({1}, {1})}}, metadata);
  EXPECT_EQ(read_safetensors(file("m.safetensors")).metadata, metadata);
}

TEST_F(SafetensorsTest, NoMetadataWritesNoMetadataEntryAndNullMetadataReadsAsNone) {
  write_safetensors(file("m.safetensors"), {{"w", tensor({1}, {1})}});
  EXPECT_EQ(read_bytes(file("m.safetensors")).find("__metadata__"), std::string::npos);
  write_bytes(file("null.safetensors"),
              with_length("{\"__metadata__\":null," + entry("w", "F32", "[1]", 0, 4) + "}",
                          std::string(4, '\0')));
  EXPECT_TRUE(read_safetensors(file("null.safetensors")).metadata.empty());
}

TEST_F(SafetensorsTest, TensorsLargerThanOneReadChunkRoundTrip) {
  // Both just over the 1 MiB conversion chunk, and not a multiple of it.
  std::vector<double> halves(530001), doubles(131075);
  for (size_t i = 0; i < halves.size(); ++i) halves[i] = static_cast<double>(i % 2048) - 1024;
  for (size_t i = 0; i < doubles.size(); ++i) doubles[i] = std::sin(static_cast<double>(i));
  write_safetensors(file("big.safetensors"), {{"h", tensor({530001}, halves, ir::DType::f16)},
                                              {"d", tensor({131075}, doubles, ir::DType::f64)}});
  const auto read = read_safetensors(file("big.safetensors"));
  EXPECT_EQ(read.tensors.at("h").data, halves);
  EXPECT_EQ(read.tensors.at("d").data, doubles);
}

TEST_F(SafetensorsTest, DataSpanningSeveralEncodingBatchesIsWrittenElementByElementInKeyOrder) {
  // 80 MiB of float32 over three tensors: more than two of the writer's 32 MiB batches, with
  // tensor and chunk boundaries inside them; every value's bytes land at its own offset.
  std::map<std::string, ir::Tensor> tensors;
  const std::vector<std::pair<std::string, size_t>> sizes = {
      {"a", 9000001}, {"b", 262143}, {"c", 11709856}};
  for (const auto& [key, n] : sizes) {
    std::vector<double> values(n);
    for (size_t i = 0; i < n; ++i)
      values[i] = std::ldexp(static_cast<double>((i * 2654435761u) % 1000003) - 500000.5, -7) +
                  std::ldexp(1.0, -40) * static_cast<double>(key[0]);
    tensors.emplace(key, tensor({static_cast<int64_t>(n)}, values));
  }
  write_safetensors(file("batches.safetensors"), tensors);
  const std::string bytes = read_bytes(file("batches.safetensors"));
  uint64_t header = 0;
  for (int i = 7; i >= 0; --i) header = (header << 8) | static_cast<unsigned char>(bytes[i]);
  size_t at = 8 + header;
  for (const auto& [key, t] : tensors)
    for (size_t i = 0; i < t.data.size(); ++i, at += 4) {
      const auto f = static_cast<float>(t.data[i]);
      uint32_t bits;
      std::memcpy(&bits, &f, 4);
      uint32_t stored = 0;
      for (int b = 3; b >= 0; --b) stored = (stored << 8) | static_cast<unsigned char>(bytes[at + b]);
      if (stored != bits) FAIL() << "tensor '" << key << "' element " << i;
    }
  EXPECT_EQ(at, bytes.size());
}

TEST_F(SafetensorsTest, WriterNamesTheFirstBadValueInFileOrderWhenSeveralBatchesHoldOne) {
  // Overflowing float32 values in the second and third batches: the second's is reported.
  std::vector<double> values(20000000, 1.0);
  values[9000000] = 1e300;
  values[17000000] = -1e300;
  expect_write_error(file("w.safetensors"), {{"w", tensor({20000000}, values)}},
                     {"'w'", "flat index 9000000", "store the tensor as F64"});
  EXPECT_TRUE(fs::is_empty(dir_));
}

// --- Python's reference layout --------------------------------------------------------------

// Writes files the way the reference safetensors writer lays them out (data ordered by the
// reference's dtype order, descending, then by name; compact JSON; "__metadata__" first;
// spaces to a multiple of 8), with numpy doing every conversion, plus the values numpy decodes.
const char* const kReferenceWriter = R"PY(
import json, struct, sys
try:
    import numpy as np
except ImportError:
    sys.exit(77)
out = sys.argv[1]
RANK = {"U8": 1, "I8": 2, "F16": 7, "BF16": 8, "I32": 9, "F32": 11, "F64": 12, "I64": 13}

def write_reference(path, tensors, metadata):
    order = sorted(tensors.items(), key=lambda kv: (-RANK[kv[1][0]], kv[0].encode("utf-8")))
    header, offset, blobs = {}, 0, []
    if metadata is not None:
        header["__metadata__"] = metadata
    for key, (dtype, shape, raw, _) in order:
        header[key] = {"dtype": dtype, "shape": list(shape), "data_offsets": [offset, offset + len(raw)]}
        offset += len(raw)
        blobs.append(raw)
    text = json.dumps(header, separators=(",", ":"), ensure_ascii=False).encode("utf-8")
    text += b" " * ((8 - len(text) % 8) % 8)
    with open(path, "wb") as f:
        f.write(struct.pack("<Q", len(text)) + text + b"".join(blobs))

def entry(dtype, array, decoded):
    little = array.astype(array.dtype.newbyteorder("<"))
    return (dtype, array.shape, little.tobytes(), [float(v).hex() for v in decoded.ravel()])

def numeric(dtype, np_dtype, values, shape):
    a = np.array(values, dtype=np_dtype).reshape(shape)
    return entry(dtype, a, a.astype(np.float64))

f16_source = [0.1, 1 / 3, 65504.0, 2.0**-24, 2.0**-25, 3 * 2.0**-25, 1e-7, -0.0,
              float("inf"), float("-inf"), float("nan"), 1 + 2.0**-11]
f16 = np.array(f16_source, dtype=np.float16).reshape(3, 4)
bf16_bits = np.array([0x3F80, 0xC020, 0x7F7F, 0x7F80, 0xFF80, 0x7FC0, 0x0001, 0x807F], dtype=np.uint16)
bf16_values = (bf16_bits.astype(np.uint32) << 16).view(np.float32).astype(np.float64)

mixed = {
    "blocks.0.weight": numeric("F32", np.float32,
        [0.1, -2.5, 3.4028234663852886e38, 1.401298464324817e-45, -0.0, 1 / 3], (2, 3)),
    "blocks.0.bias": numeric("F64", np.float64, [0.1, 5e-324, float("-inf"), float("nan")], (4,)),
    "half": entry("F16", f16, f16.astype(np.float64)),
    "brain": ("BF16", (2, 2, 2), bf16_bits.astype("<u2").tobytes(),
              [float(v).hex() for v in bf16_values]),
    "ids": numeric("I64", np.int64, [-2**63, 2**53, -2**53, 0, 2**62], (5,)),
    "counts": numeric("I32", np.int32, [-2**31, 2**31 - 1], (2,)),
    "tiny": numeric("I8", np.int8, [-128, 0, 127], (3,)),
    "mask": numeric("U8", np.uint8, [0, 255], (2,)),
    "empty": numeric("F32", np.float32, [], (0, 3)),
    "scalar": numeric("F64", np.float64, [42.5], ()),
    "encoder.größe": numeric("F32", np.float32, [7.0], (1,)),
}
write_reference(out + "/mixed.safetensors", mixed, {"format": "pt", "note": "größe ☃"})
expected = {k: {"dtype": v[0], "shape": list(v[1]), "values": v[3]} for k, v in mixed.items()}
expected["half"]["source"] = [float(v).hex() for v in f16_source]
expected["half"]["bits"] = [int(b) for b in f16.view(np.uint16).ravel()]
with open(out + "/mixed.json", "w", encoding="utf-8") as f:
    json.dump(expected, f, ensure_ascii=False)

single = {
    "b": numeric("F32", np.float32, [1.5, -2.0, 0.25], (3,)),
    "a.weight": numeric("F32", np.float32, [0.1, 0.2, 0.3, 0.4], (2, 2)),
    "a.bias": numeric("F32", np.float32, [-1e-3, 1e3], (2,)),
}
write_reference(out + "/single.safetensors", single, {"format": "pt"})
)PY";

// Runs the reference writer once for all tests of the suite.
class PythonReferenceLayout : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = testing_paths::temp_dir("safetensors-reference");
    if (!fs::exists("/usr/bin/python3")) {
      skip_reason_ = "/usr/bin/python3 not found";
      return;
    }
    std::ofstream(file("writer.py")) << kReferenceWriter;
    const std::string command = "/usr/bin/python3 '" + file("writer.py") + "' '" + dir_ + "' 2>'" +
                                file("python.err") + "'";
    const int status = std::system(command.c_str());
    if (WIFEXITED(status) && WEXITSTATUS(status) == 77)
      skip_reason_ = "numpy is not installed for /usr/bin/python3";
    else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
      failure_ = "the reference writer failed: " + read_bytes(file("python.err"));
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }
  void SetUp() override {
    if (!skip_reason_.empty()) GTEST_SKIP() << skip_reason_;
    ASSERT_EQ(failure_, "");
  }
  static std::string file(const std::string& name) { return (fs::path(dir_) / name).string(); }

  static inline std::string dir_, skip_reason_, failure_;
};

double from_hex(const std::string& text) { return std::strtod(text.c_str(), nullptr); }

TEST_F(PythonReferenceLayout, ReaderDecodesEveryDtypeOfAFileInTheReferenceLayoutAsNumpyDoes) {
  const auto checkpoint = read_safetensors(file("mixed.safetensors"));
  const auto expected = nlohmann::json::parse(read_bytes(file("mixed.json")));
  EXPECT_EQ(checkpoint.metadata,
            (std::map<std::string, std::string>{{"format", "pt"}, {"note", "größe ☃"}}));
  ASSERT_EQ(checkpoint.tensors.size(), expected.size());
  for (const auto& [key, want] : expected.items()) {
    SCOPED_TRACE(key);
    ASSERT_TRUE(checkpoint.tensors.count(key));
    const ir::Tensor& got = checkpoint.tensors.at(key);
    EXPECT_STREQ(ir::dtype_name(got.dtype), want["dtype"].get<std::string>().c_str());
    EXPECT_EQ(got.shape, want["shape"].get<ir::Shape>());
    const auto values = want["values"].get<std::vector<std::string>>();
    ASSERT_EQ(got.data.size(), values.size());
    for (size_t i = 0; i < values.size(); ++i)
      EXPECT_TRUE(same_value(from_hex(values[i]), got.data[i])) << i << ": " << values[i];
  }
}

TEST_F(PythonReferenceLayout, F16EncodingOfDoublesGivesTheSameBitsAsNumpy) {
  const auto expected = nlohmann::json::parse(read_bytes(file("mixed.json")))["half"];
  const auto source = expected["source"].get<std::vector<std::string>>();
  const auto bits = expected["bits"].get<std::vector<uint16_t>>();
  std::vector<double> values;
  for (const std::string& s : source) values.push_back(from_hex(s));
  write_safetensors(file("half.safetensors"), {{"half", tensor({3, 4}, values, ir::DType::f16)}});
  const std::string bytes = read_bytes(file("half.safetensors"));
  const std::string data = bytes.substr(bytes.size() - 2 * bits.size());
  for (size_t i = 0; i < bits.size(); ++i) {
    const auto stored = static_cast<uint16_t>(static_cast<unsigned char>(data[2 * i]) |
                                              static_cast<unsigned char>(data[2 * i + 1]) << 8);
    EXPECT_EQ(stored, bits[i]) << "value " << source[i];
  }
}

TEST_F(PythonReferenceLayout, WriterBytesEqualTheReferenceLayoutForSingleDtypeTensors) {
  const auto checkpoint = read_safetensors(file("single.safetensors"));
  write_safetensors(file("ours.safetensors"), checkpoint.tensors, checkpoint.metadata);
  EXPECT_EQ(read_bytes(file("ours.safetensors")), read_bytes(file("single.safetensors")));
}

// --- Damaged files -------------------------------------------------------------------------

std::string small_valid_file(const std::string& path) {
  write_safetensors(path,
                    {{"a", tensor({2}, {1, -2}, ir::DType::f16)},
                     {"b", tensor({1, 2}, {0.5, 3}, ir::DType::f32)},
                     {"c", tensor({1}, {7}, ir::DType::i64)}},
                    {{"format", "pt"}});
  return read_bytes(path);
}

TEST_F(SafetensorsTest, TruncationAtEveryOffsetIsAnErrorNeverACrash) {
  const std::string whole = small_valid_file(file("whole.safetensors"));
  ASSERT_NO_THROW(read_safetensors(file("whole.safetensors")));
  const std::string path = file("cut.safetensors");
  for (size_t length = 0; length < whole.size(); ++length) {
    write_bytes(path, whole.substr(0, length));
    try {
      read_safetensors(path);
      ADD_FAILURE() << "no error for the first " << length << " of " << whole.size() << " bytes";
    } catch (const ir::Error& e) {
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    } catch (const std::exception& e) {
      ADD_FAILURE() << "length " << length << ": not an ir::Error: " << e.what();
    }
  }
}

TEST_F(SafetensorsTest, CorruptingAnyHeaderByteGivesAnIrErrorOrAValidReadNeverACrash) {
  const std::string whole = small_valid_file(file("whole.safetensors"));
  const std::string path = file("flip.safetensors");
  size_t errors = 0;
  for (size_t at = 0; at < whole.size() - 20; ++at) {  // the last 20 bytes are tensor data
    for (unsigned char replacement : {'\0', '"', '9', '{', ']', '\xff'}) {
      std::string damaged = whole;
      damaged[at] = static_cast<char>(replacement);
      write_bytes(path, damaged);
      try {
        read_safetensors(path);
      } catch (const ir::Error&) {
        ++errors;
      } catch (const std::exception& e) {
        ADD_FAILURE() << "byte " << at << " -> " << int(replacement) << ": not an ir::Error: " << e.what();
      }
    }
  }
  EXPECT_GT(errors, 0u);
}

TEST_F(SafetensorsTest, FileShorterThanTheLengthFieldIsRejected) {
  expect_read_error(std::string("\x08\x00\x00", 3), {"3 bytes", "fewer than the 8-byte header length"});
}

TEST_F(SafetensorsTest, HeaderLengthBeyondTheFileIsRejected) {
  expect_read_error(le64(1000) + "{}", {"1000 bytes", "only 2 bytes follow"});
  expect_read_error(le64(~uint64_t{0}) + "{}", {"18446744073709551615"});
}

TEST_F(SafetensorsTest, HeaderLengthAbove100MiBIsRejectedWithoutReadingTheHeader) {
  const std::string path = file("huge.safetensors");
  const uint64_t header_bytes = (uint64_t{100} << 20) + 1;
  write_bytes(path, le64(header_bytes));
  fs::resize_file(path, 8 + header_bytes);  // sparse: no disk space is used
  try {
    read_safetensors(path);
    ADD_FAILURE() << "no error";
  } catch (const ir::Error& e) {
    EXPECT_NE(std::string(e.what()).find("100 MiB"), std::string::npos) << e.what();
  }
}

TEST_F(SafetensorsTest, HeaderThatIsNotJsonIsRejectedNamingTheFile) {
  expect_read_error(with_length("{\"a\":"), {"not valid JSON"});
  expect_read_error(with_length("{\"a\" 1}"), {"not valid JSON"});
  expect_read_error(with_length("{\"\xff\":{}}"), {"not valid JSON"});  // invalid UTF-8
  expect_read_error(with_length(""), {"not valid JSON"});
}

TEST_F(SafetensorsTest, HeaderThatIsJsonButNotAnObjectIsRejected) {
  expect_read_error(with_length("[1, 2]  "), {"not an object"});
  expect_read_error(with_length("\"text\""), {"not an object"});
}

TEST_F(SafetensorsTest, UnknownDtypeIsRejectedNamingTheKeyAndTheDtype) {
  for (const std::string dtype : {"F8_E4M3", "BOOL", "I16", "float32"})
    expect_read_error(with_length("{" + entry("enc.weight", dtype, "[1]", 0, 1) + "}",
                                  std::string(1, '\0')),
                      {"'enc.weight'", "'" + dtype + "'", "F32, F16, BF16"});
}

TEST_F(SafetensorsTest, ShapeMustBeAListOfNonNegativeIntegers) {
  for (const std::string shape : {"[-1]", "[2.0]", "[\"2\"]", "2", "[1, null]"})
    expect_read_error(with_length("{" + entry("w", "F32", shape, 0, 8) + "}", std::string(8, '\0')),
                      {"'w'", "shape"});
}

TEST_F(SafetensorsTest, MalformedDataOffsetsAreRejectedNamingTheKey) {
  for (const std::string offsets : {"[4, 0]", "[0]", "[0, 4, 8]", "[-4, 0]", "[0, 4.0]", "{}"})
    expect_read_error(
        with_length("{\"w\":{\"dtype\":\"F32\",\"shape\":[1],\"data_offsets\":" + offsets + "}}",
                    std::string(4, '\0')),
        {"'w'", "data_offsets"});
}

TEST_F(SafetensorsTest, EntryWithoutAFieldIsRejectedNamingTheKeyAndField) {
  expect_read_error(with_length("{\"w\":{\"dtype\":\"F32\",\"shape\":[1]}}", std::string(4, '\0')),
                    {"'w'", "data_offsets"});
  expect_read_error(with_length("{\"w\":[1]}", ""), {"'w'", "expected an object"});
}

TEST_F(SafetensorsTest, OverlappingOffsetsAreRejectedNamingBothTensors) {
  expect_read_error(with_length("{" + entry("a", "F32", "[2]", 0, 8) + "," +
                                    entry("b", "F32", "[2]", 4, 12) + "}",
                                std::string(12, '\0')),
                    {"'b'", "overlaps", "'a'"});
}

TEST_F(SafetensorsTest, GapBetweenTensorsIsRejected) {
  expect_read_error(with_length("{" + entry("a", "F32", "[1]", 0, 4) + "," +
                                    entry("b", "F32", "[1]", 8, 12) + "}",
                                std::string(12, '\0')),
                    {"bytes [4, 8)", "belong to no tensor"});
}

TEST_F(SafetensorsTest, FirstTensorNotStartingAtZeroIsRejected) {
  expect_read_error(with_length("{" + entry("a", "F32", "[1]", 4, 8) + "}", std::string(8, '\0')),
                    {"bytes [0, 4)", "belong to no tensor"});
}

TEST_F(SafetensorsTest, OffsetsPastTheEndOfTheFileAreRejected) {
  expect_read_error(with_length("{" + entry("a", "F32", "[4]", 0, 16) + "}", std::string(8, '\0')),
                    {"'a'", "past the end", "truncated"});
}

TEST_F(SafetensorsTest, BytesAfterTheLastTensorAreRejected) {
  expect_read_error(with_length("{" + entry("a", "F32", "[1]", 0, 4) + "}", std::string(6, '\0')),
                    {"6 bytes", "end at byte 4", "belong to no tensor"});
  expect_read_error(with_length("{}", "x"), {"1 bytes", "belong to no tensor"});
}

TEST_F(SafetensorsTest, ByteSizeNotMatchingShapeTimesDtypeIsRejectedNamingTheKey) {
  expect_read_error(with_length("{" + entry("w", "F16", "[3]", 0, 8) + "}", std::string(8, '\0')),
                    {"'w'", "[3]", "F16", "needs 6 bytes", "hold 8"});
}

TEST_F(SafetensorsTest, ShapeWhoseByteSizeOverflowsIsRejected) {
  expect_read_error(with_length("{" + entry("w", "F64", "[4294967296, 4294967296]", 0, 0) + "}"),
                    {"'w'", "too large"});
}

TEST_F(SafetensorsTest, NonStringMetadataValueIsRejectedNamingTheMetadataKey) {
  expect_read_error(with_length("{\"__metadata__\":{\"epoch\":3}}"), {"metadata 'epoch'", "strings"});
  expect_read_error(with_length("{\"__metadata__\":[]}"), {"__metadata__"});
}

TEST_F(SafetensorsTest, DuplicateTensorNameIsRejected) {
  expect_read_error(with_length("{" + entry("w", "F32", "[1]", 0, 4) + "," +
                                    entry("w", "F32", "[1]", 4, 8) + "}",
                                std::string(8, '\0')),
                    {"'w' twice"});
}

TEST_F(SafetensorsTest, I64ValueThatADoubleCannotHoldIsRejectedNamingTheKeyAndIndex) {
  expect_read_error(with_length("{" + entry("step", "I64", "[2]", 0, 16) + "}",
                                le64(5) + le64((uint64_t{1} << 53) + 1)),
                    {"'step'", "flat index 1", "2^53"});
}

TEST_F(SafetensorsTest, MissingFileIsRejectedNamingThePath) {
  try {
    read_safetensors(file("absent.safetensors"));
    ADD_FAILURE() << "no error";
  } catch (const ir::Error& e) {
    EXPECT_NE(std::string(e.what()).find(file("absent.safetensors")), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("no such file"), std::string::npos);
  }
  EXPECT_THROW(read_safetensors(dir_), ir::Error);
}

}  // namespace
