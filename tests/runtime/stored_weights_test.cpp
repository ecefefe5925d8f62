// Loading with LoadOptions::keep_synaptic_weights_stored: the fixed-point conv2d/linear weights
// stay in the file's storage with the values a full load decodes, decode_stored_weights gives
// back the full load's graph, and a damaged binary is refused with the same error either way.
#include <gtest/gtest.h>

#include <fstream>

#include "ir/error.h"
#include "runtime/binary_layout.h"
#include "runtime/program.h"
#include "tests/runtime/binary_testing.h"
#include "tests/test_paths.h"

namespace {

using namespace binary_testing;

std::string write_file(const std::string& name, const std::string& bytes) {
  static const std::string dir = testing_paths::temp_dir("stored_weights");
  const std::string path = dir + "/" + name;
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

runtime::Program load_stored(const std::string& path) {
  runtime::LoadOptions options;
  options.keep_synaptic_weights_stored = true;
  return runtime::load_program(path, options);
}

// The error loading `path` gives, "" when it loads.
std::string error_of(const std::string& path, bool stored) {
  try {
    if (stored) load_stored(path);
    else runtime::load_program(path);
  } catch (const ir::Error& e) {
    return e.what();
  }
  return "";
}

TEST(StoredWeights, StoredWeightsHoldTheCodesAFullLoadDecodesAndNothingElseIsStored) {
  const std::string path = write_file("tiny.ntb", tiny_binary());
  const runtime::Program full = runtime::load_program(path);
  const runtime::Program stored = load_stored(path);
  ASSERT_FALSE(stored.stored_weights.empty());
  ASSERT_NE(stored.image, nullptr);
  EXPECT_TRUE(full.stored_weights.empty());
  for (const auto& [key, t] : stored.stored_weights) {
    EXPECT_EQ(stored.graph.params.count(key), 0u) << key;
    const ir::Tensor& want = full.graph.params.at(key);
    EXPECT_EQ(t.shape, want.shape) << key;
    EXPECT_EQ(t.dtype, want.dtype) << key;
    ASSERT_EQ(t.numel(), static_cast<int64_t>(want.data.size())) << key;
    for (size_t i = 0; i < want.data.size(); ++i)
      ASSERT_EQ(static_cast<double>(t.code(i)), want.data[i]) << key << " element " << i;
  }
  EXPECT_EQ(stored.graph.params.size() + stored.stored_weights.size(), full.graph.params.size());
  for (const ir::Node& n : full.graph.nodes)
    for (const auto& [role, key] : n.params)
      if (stored.stored_weights.count(key)) {
        EXPECT_EQ(role, "weight");
        EXPECT_TRUE(n.op == ir::Op::conv2d || n.op == ir::Op::linear) << n.name;
        EXPECT_TRUE(n.attrs.get_bool("fixed_point", false)) << n.name;
      }
}

TEST(StoredWeights, DecodingTheStoredWeightsGivesTheFullLoadsGraph) {
  const std::string path = write_file("tiny-decode.ntb", tiny_binary());
  runtime::Program stored = load_stored(path);
  runtime::decode_stored_weights(stored);
  EXPECT_TRUE(stored.stored_weights.empty());
  EXPECT_EQ(stored.image, nullptr);
  expect_graph_equal(runtime::load_program(path).graph, stored.graph);
}

TEST(StoredWeights, FlatbufferFlipsPastTheChecksumGiveTheSameErrorAsAFullLoad) {
  const std::string& original = small_binary();
  const runtime::BinaryHeader header = runtime::decode_header(original);
  int refused = 0;
  for (size_t at = runtime::kHeaderBytes; at < runtime::kHeaderBytes + header.flatbuffer_bytes;
       at += 11) {
    std::string file = original;
    file[at] = static_cast<char>(file[at] ^ (1 << (at % 8)));
    reseal(file);
    const std::string path = write_file("flip.ntb", file);
    const std::string full = error_of(path, false);
    EXPECT_EQ(error_of(path, true), full) << "flip at byte " << at;
    refused += !full.empty();
  }
  EXPECT_GT(refused, 0);
}

TEST(StoredWeights, TruncatedAndSegmentDamagedBinariesGiveTheSameErrorAsAFullLoad) {
  const std::string& original = small_binary();
  for (size_t size : {size_t{0}, size_t{10}, original.size() / 2, original.size() - 1}) {
    const std::string path = write_file("cut.ntb", original.substr(0, size));
    const std::string full = error_of(path, false);
    EXPECT_FALSE(full.empty()) << size;
    EXPECT_EQ(error_of(path, true), full) << size;
  }
  std::string file = original;
  file[file.size() - 3] ^= 0x10;  // inside the last segment: its checksum fails
  const std::string path = write_file("flip-segment.ntb", file);
  EXPECT_NE(error_of(path, false).find("checksum"), std::string::npos);
  EXPECT_EQ(error_of(path, true), error_of(path, false));
}

}  // namespace
