// The NIR file reader on the corpus tests/nir/nir_corpus.py writes (the ctest fixture
// nir_corpus): types, parameter shapes, values and dtypes, strings, edges, nesting, and the
// reader's refusals, each naming the file, the node and the dataset.
#include "compiler/frontend/nir_file.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "ir/error.h"
#include "tests/test_paths.h"
#include "tests/testing.h"

namespace {

namespace fs = std::filesystem;
using frontend::nir::File;
using frontend::nir::Node;
using frontend::nir::read_nir;
using testing_helpers::message_of;

const Node& child(const Node& graph, const std::string& name) {
  for (const Node& n : graph.nodes)
    if (n.name == name) return n;
  throw ir::Error("no node " + name + " in graph " + graph.name);
}

std::vector<std::string> names(const Node& graph) {
  std::vector<std::string> out;
  for (const Node& n : graph.nodes) out.push_back(n.name);
  return out;
}

// numpy's (start + step * arange(n)).astype(float32), as nir_corpus.py's ramp writes it.
std::vector<double> float32_ramp(int n, double start, double step) {
  std::vector<double> out;
  for (int i = 0; i < n; ++i) out.push_back(static_cast<float>(start + step * i));
  return out;
}

using Edges = std::vector<std::pair<std::string, std::string>>;

TEST(NirFileTest, ReadsTheVersionAndTheTopGraphWithItsNodesInNameOrder) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = read_nir(dir + "/prim_lif.nir");
  EXPECT_EQ(file.path, dir + "/prim_lif.nir");
  EXPECT_EQ(file.version, "1.0.7");
  EXPECT_EQ(file.graph.type, "NIRGraph");
  EXPECT_EQ(file.graph.name, "");
  EXPECT_EQ(names(file.graph), (std::vector<std::string>{"input", "lif", "output"}));
  EXPECT_EQ(file.graph.edges, (Edges{{"input", "lif"}, {"lif", "output"}}));
  EXPECT_TRUE(file.graph.params.empty());
}

TEST(NirFileTest, ReadsLifParametersAsFloat32TensorsOfTheNeuronShape) {
  REQUIRE_NIR_CORPUS(dir);
  const File lif_file = read_nir(dir + "/prim_lif.nir");
  const Node& lif = child(lif_file.graph, "lif");
  EXPECT_EQ(lif.type, "LIF");
  const std::map<std::string, std::vector<double>> expected = {
      {"tau", float32_ramp(4, 0.010, 0.001)},        {"r", float32_ramp(4, 1.0, 0.05)},
      {"v_leak", float32_ramp(4, 0.0, 0.01)},        {"v_threshold", float32_ramp(4, 1.0, 0.1)},
      {"v_reset", float32_ramp(4, 0.0, -0.01)}};
  ASSERT_EQ(lif.params.size(), expected.size());
  for (const auto& [key, values] : expected) {
    const auto& param = lif.params.at(key);
    EXPECT_FALSE(param.text) << key;
    EXPECT_EQ(param.tensor.shape, ir::Shape{4}) << key;
    EXPECT_EQ(param.tensor.dtype, ir::DType::f32) << key;
    EXPECT_EQ(param.tensor.data, values) << key;
  }
  EXPECT_FALSE(child(read_nir(dir + "/prim_lif_no_reset.nir").graph, "lif").params.count("v_reset"));
}

TEST(NirFileTest, ReadsEveryPrimitiveWithItsTypeString) {
  REQUIRE_NIR_CORPUS(dir);
  const std::map<std::string, std::pair<std::string, std::string>> files = {
      {"prim_affine.nir", {"affine", "Affine"}},     {"prim_linear.nir", {"linear", "Linear"}},
      {"prim_scale.nir", {"scale", "Scale"}},        {"prim_threshold.nir", {"threshold", "Threshold"}},
      {"prim_conv1d.nir", {"conv", "Conv1d"}},       {"prim_conv2d.nir", {"conv", "Conv2d"}},
      {"prim_conv2d_groups.nir", {"conv", "Conv2d"}},
      {"prim_sumpool2d.nir", {"pool", "SumPool2d"}}, {"prim_avgpool2d.nir", {"pool", "AvgPool2d"}},
      {"prim_flatten.nir", {"flatten", "Flatten"}},  {"prim_delay.nir", {"delay", "Delay"}},
      {"prim_i.nir", {"i", "I"}},                    {"prim_if.nir", {"if", "IF"}},
      {"prim_li.nir", {"li", "LI"}},                 {"prim_lif.nir", {"lif", "LIF"}},
      {"prim_cubali.nir", {"cubali", "CubaLI"}},     {"prim_cubalif.nir", {"cubalif", "CubaLIF"}},
      {"prim_input.nir", {"input", "Input"}}};
  for (const auto& [file, node] : files) {
    const File nir = read_nir(dir + "/" + file);
    EXPECT_EQ(child(nir.graph, node.first).type, node.second) << file;
    EXPECT_EQ(child(nir.graph, "output").type, "Output") << file;
  }
}

TEST(NirFileTest, ReadsInputAndOutputShapesAsInt64Arrays) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = read_nir(dir + "/conv_net.nir");
  const auto& shape = child(file.graph, "input").params.at("shape").tensor;
  EXPECT_EQ(shape.shape, ir::Shape{3});
  EXPECT_EQ(shape.dtype, ir::DType::i64);
  EXPECT_EQ(shape.data, (std::vector<double>{2, 8, 8}));
  EXPECT_EQ(child(file.graph, "output").params.at("shape").tensor.data, std::vector<double>{5});
}

TEST(NirFileTest, ReadsIntegerScalarsAsShapeEmptyTensorsAndStringParametersAsText) {
  REQUIRE_NIR_CORPUS(dir);
  const File conv_file = read_nir(dir + "/prim_conv1d.nir");
  const Node& conv = child(conv_file.graph, "conv");
  EXPECT_EQ(conv.params.at("weight").tensor.shape, (ir::Shape{4, 2, 3}));
  EXPECT_EQ(conv.params.at("bias").tensor.data, float32_ramp(4, 0.0, 0.1));
  for (const auto& [key, value] : std::map<std::string, double>{
           {"stride", 1}, {"dilation", 1}, {"groups", 1}, {"input_shape", 10}}) {
    const auto& t = conv.params.at(key).tensor;
    EXPECT_EQ(t.shape, ir::Shape{}) << key;
    EXPECT_EQ(t.dtype, ir::DType::i64) << key;
    EXPECT_EQ(t.data, std::vector<double>{value}) << key;
  }
  ASSERT_TRUE(conv.params.at("padding").text);
  EXPECT_EQ(*conv.params.at("padding").text, "same");
  EXPECT_TRUE(conv.params.at("padding").tensor.data.empty());
}

TEST(NirFileTest, ReadsConv2dPairsAsTwoElementArrays) {
  REQUIRE_NIR_CORPUS(dir);
  const File conv_file = read_nir(dir + "/prim_conv2d.nir");
  const Node& conv = child(conv_file.graph, "conv");
  EXPECT_EQ(conv.params.at("weight").tensor.shape, (ir::Shape{4, 2, 3, 3}));
  EXPECT_EQ(conv.params.at("stride").tensor.data, (std::vector<double>{1, 2}));
  EXPECT_EQ(conv.params.at("padding").tensor.data, (std::vector<double>{1, 0}));
  EXPECT_EQ(conv.params.at("dilation").tensor.data, (std::vector<double>{2, 1}));
  EXPECT_EQ(conv.params.at("input_shape").tensor.data, (std::vector<double>{6, 6}));
  EXPECT_EQ(conv.params.at("groups").tensor.data, std::vector<double>{1});
  const File grouped_file = read_nir(dir + "/prim_conv2d_groups.nir");
  EXPECT_EQ(child(grouped_file.graph, "conv").params.at("groups").tensor.data, std::vector<double>{2});
}

TEST(NirFileTest, RecordsTheNearestDTypeOfFloat64AndIntegerDatasets) {
  REQUIRE_NIR_CORPUS(dir);
  const File scale_file = read_nir(dir + "/prim_scale.nir");
  const auto& scale = child(scale_file.graph, "scale").params.at("scale").tensor;
  EXPECT_EQ(scale.dtype, ir::DType::f64);
  EXPECT_EQ(scale.data, (std::vector<double>{0.5, 0.75, 1.0, 1.25}));
  const File r_file = read_nir(dir + "/prim_i.nir");
  const auto& r = child(r_file.graph, "i").params.at("r").tensor;
  EXPECT_EQ(r.dtype, ir::DType::i32);
  EXPECT_EQ(r.data, (std::vector<double>{1, 2, 3, 4}));
}

TEST(NirFileTest, ReadsAFixedLengthTypeString) {
  REQUIRE_NIR_CORPUS(dir);  // prim_scale.nir's Scale node has its `type` as numpy bytes
  EXPECT_EQ(child(read_nir(dir + "/prim_scale.nir").graph, "scale").type, "Scale");
}

TEST(NirFileTest, ReadsMultiDimensionalParametersRowMajor) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = read_nir(dir + "/prim_linear.nir");
  const auto& w = child(file.graph, "linear").params.at("weight").tensor;
  EXPECT_EQ(w.shape, (ir::Shape{3, 4}));
  std::vector<double> expected;
  for (int i = 0; i < 12; ++i) expected.push_back(static_cast<float>(i / 10.0));
  EXPECT_EQ(w.data, expected);
  const File threshold_file = read_nir(dir + "/conv_net.nir");
  const auto& threshold = child(threshold_file.graph, "if1").params.at("v_threshold").tensor;
  EXPECT_EQ(threshold.shape, (ir::Shape{4, 4, 4}));
  EXPECT_EQ(threshold.data, float32_ramp(64, 1.0, 0.01));
}

TEST(NirFileTest, ReadsTheEdgesOfTheFcNetInFileOrder) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = read_nir(dir + "/fc_lif_net.nir");
  EXPECT_EQ(file.graph.edges, (Edges{{"input", "fc1"}, {"fc1", "lif1"}, {"lif1", "fc2"},
                                     {"fc2", "li2"}, {"li2", "output"}}));
  EXPECT_EQ(child(file.graph, "fc1").params.at("weight").tensor.shape, (ir::Shape{12, 16}));
  EXPECT_EQ(child(file.graph, "fc2").params.at("weight").tensor.shape, (ir::Shape{4, 12}));
  EXPECT_EQ(child(file.graph, "li2").type, "LI");
}

TEST(NirFileTest, ReadsRecurrentAndFanInEdgesAsStored) {
  REQUIRE_NIR_CORPUS(dir);
  const File recurrent = read_nir(dir + "/recurrent_cubalif_net.nir");
  EXPECT_EQ(recurrent.graph.edges,
            (Edges{{"input", "fc_in"}, {"fc_in", "lif"}, {"lif", "rec"}, {"rec", "lif"},
                   {"lif", "fc_out"}, {"fc_out", "li"}, {"li", "output"}}));
  EXPECT_EQ(child(recurrent.graph, "lif").params.at("w_in").tensor.data, float32_ramp(8, 1.0, 0.01));
  const File fan_in = read_nir(dir + "/fan_in.nir");
  EXPECT_EQ(fan_in.graph.edges, (Edges{{"input", "fc_a"}, {"input", "fc_b"}, {"fc_a", "lif"},
                                       {"fc_b", "lif"}, {"lif", "output"}}));
}

TEST(NirFileTest, ReadsANestedGraphAndSkipsMetadataGroups) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = read_nir(dir + "/nested_subgraph.nir");
  EXPECT_EQ(names(file.graph), (std::vector<std::string>{"fc1", "fc2", "input", "output", "sub"}));
  const Node& sub = child(file.graph, "sub");
  EXPECT_EQ(sub.type, "NIRGraph");
  EXPECT_EQ(names(sub), (std::vector<std::string>{"input", "lif", "output"}));
  EXPECT_EQ(sub.edges, (Edges{{"input", "lif"}, {"lif", "output"}}));
  EXPECT_EQ(child(sub, "lif").params.at("tau").tensor.shape, ir::Shape{3});
  EXPECT_TRUE(file.graph.params.empty());  // the metadata groups are not parameters
  EXPECT_TRUE(sub.params.empty());
}

TEST(NirFileTest, ReadsAnEmptyGraphWhoseEdgesH5pyWroteAsAnEmptyFloatArray) {
  REQUIRE_NIR_CORPUS(dir);
  const File file = read_nir(dir + "/empty_graph.nir");
  EXPECT_TRUE(file.graph.nodes.empty());
  EXPECT_TRUE(file.graph.edges.empty());
}

TEST(NirFileTest, ReadsTheDelayNetsDelaysAsFloat64) {
  REQUIRE_NIR_CORPUS(dir);
  const File delay_file = read_nir(dir + "/delay_net.nir");
  const auto& delay = child(delay_file.graph, "delay").params.at("delay").tensor;
  EXPECT_EQ(delay.dtype, ir::DType::f64);
  std::vector<double> expected;
  for (int i = 0; i < 4; ++i) expected.push_back(0.001 + 0.001 * i);  // numpy's float64 ramp
  EXPECT_EQ(delay.data, expected);
}

// The corpus's manifest: every file, and for the malformed ones who refuses them and with what.
nlohmann::json manifest(const std::string& dir) {
  return nlohmann::json::parse(testing_helpers::read_file(dir + "/manifest.json"));
}

TEST(NirFileTest, LeavesSemanticErrorsToTheLoweringAndReadsThoseFiles) {
  REQUIRE_NIR_CORPUS(dir);
  int checked = 0;
  const nlohmann::json files = manifest(dir)["files"];
  for (const auto& entry : files) {
    if (entry.value("refused_by", "") != "lower") continue;
    const std::string path = dir + "/" + entry["file"].get<std::string>();
    EXPECT_EQ(message_of([&] { read_nir(path); }), "(no ir::Error thrown)") << path;
    ++checked;
  }
  EXPECT_EQ(checked, 6);
  EXPECT_EQ(child(read_nir(dir + "/bad_unknown_type.nir").graph, "fruit").type, "Banana");
}

TEST(NirFileTest, RefusesEveryLayoutErrorOfTheCorpusNamingFileNodeAndDataset) {
  REQUIRE_NIR_CORPUS(dir);
  int checked = 0;
  const nlohmann::json files = manifest(dir)["files"];
  for (const auto& entry : files) {
    if (entry.value("refused_by", "") != "read") continue;
    const std::string path = dir + "/" + entry["file"].get<std::string>();
    const std::string message = message_of([&] { read_nir(path); });
    EXPECT_CONTAINS(message, "cannot read NIR file '" + path + "'");
    for (const auto& part : entry["error_contains"]) EXPECT_CONTAINS(message, part.get<std::string>());
    ++checked;
  }
  EXPECT_EQ(checked, 12);
}

TEST(NirFileTest, RefusesAHugeDeclaredDatasetBeforeReadingIt) {
  REQUIRE_NIR_CORPUS(dir);
  const std::string message = message_of([&] { read_nir(dir + "/bad_huge_dataset.nir"); });
  EXPECT_CONTAINS(message, "1048576 x 1048576");
  EXPECT_CONTAINS(message, "limit of 134217728");
  const std::string beyond = message_of([&] { read_nir(dir + "/bad_dataset_beyond_file.nir"); });
  EXPECT_CONTAINS(beyond, "4096 x 4096 elements (134217728 bytes) but the file has only");
}

TEST(NirFileTest, RefusesATruncatedFile) {
  REQUIRE_NIR_CORPUS(dir);
  const std::string bytes = testing_helpers::read_file(dir + "/fc_lif_net.nir");
  ASSERT_GT(bytes.size(), 4096u);
  const std::string cut = testing_paths::temp_dir("nir-truncated") + "/fc_lif_net.nir";
  for (const size_t keep : {bytes.size() / 2, bytes.size() - 100, size_t{600}}) {
    std::ofstream(cut, std::ios::binary | std::ios::trunc) << bytes.substr(0, keep);
    const std::string message = message_of([&] { read_nir(cut); });
    EXPECT_CONTAINS(message, "cannot read NIR file '" + cut + "'");
    EXPECT_CONTAINS(message, "truncated");
  }
}

TEST(NirFileTest, ReadingPrintsNothingOfHdf5sOwnErrors) {
  REQUIRE_NIR_CORPUS(dir);
  ::testing::internal::CaptureStderr();
  message_of([&] { read_nir(dir + "/bad_no_version.nir"); });
  message_of([&] { read_nir(dir + "/bad_compound_dataset.nir"); });
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// These need no corpus (and so no h5py).
TEST(NirFileReaderTest, RefusesAMissingFileAndAFileThatIsNotHdf5) {
  EXPECT_CONTAINS(message_of([] { read_nir("/nonexistent/net.nir"); }),
                  "cannot read NIR file '/nonexistent/net.nir': no such file");
  const std::string text = testing_paths::temp_dir("nir-text") + "/net.nir";
  std::ofstream(text) << "input,lif\nlif,output\n";
  EXPECT_CONTAINS(message_of([&] { read_nir(text); }), "not an HDF5 file");
  const std::string empty = testing_paths::temp_dir("nir-empty") + "/net.nir";
  std::ofstream(empty).flush();
  EXPECT_CONTAINS(message_of([&] { read_nir(empty); }), "not an HDF5 file");
}


// read_nir_image: the same reading from the bytes in memory. Values compare bit for bit.
bool same_node(const Node& a, const Node& b) {
  if (a.name != b.name || a.type != b.type || a.edges != b.edges || a.params.size() != b.params.size() ||
      a.nodes.size() != b.nodes.size())
    return false;
  for (const auto& [key, p] : a.params) {
    const auto it = b.params.find(key);
    if (it == b.params.end() || it->second.text != p.text || it->second.tensor.shape != p.tensor.shape ||
        it->second.tensor.dtype != p.tensor.dtype ||
        it->second.tensor.data.size() != p.tensor.data.size() ||
        (!p.tensor.data.empty() &&  // memcmp's pointers must not be null, even for 0 bytes
         std::memcmp(it->second.tensor.data.data(), p.tensor.data.data(),
                     p.tensor.data.size() * sizeof(double)) != 0))  // bit for bit: NaN included
      return false;
  }
  for (size_t i = 0; i < a.nodes.size(); ++i)
    if (!same_node(a.nodes[i], b.nodes[i])) return false;
  return true;
}

TEST(NirFileTest, ReadsEveryCorpusFileFromMemoryAsFromItsPath) {
  REQUIRE_NIR_CORPUS(dir);
  int read = 0, refused = 0;
  const nlohmann::json files = manifest(dir)["files"];
  for (const auto& entry : files) {
    const std::string path = dir + "/" + entry["file"].get<std::string>();
    const std::string bytes = testing_helpers::read_file(path);
    const std::string from_path = message_of([&] { read_nir(path); });
    const std::string from_memory =
        message_of([&] { frontend::nir::read_nir_image(bytes, path); });
    EXPECT_EQ(from_memory, from_path) << path;
    if (from_path != "(no ir::Error thrown)") {
      ++refused;
      continue;
    }
    const File a = read_nir(path), b = frontend::nir::read_nir_image(bytes, path);
    EXPECT_EQ(b.path, path);
    EXPECT_EQ(b.version, a.version) << path;
    EXPECT_TRUE(same_node(a.graph, b.graph)) << path;
    ++read;
  }
  EXPECT_GT(read, 20);
  EXPECT_GE(refused, 12);
}

TEST(NirFileReaderTest, RefusesBytesInMemoryThatAreNotHdf5OrAreTruncated) {
  EXPECT_CONTAINS(message_of([] { frontend::nir::read_nir_image("", "empty.nir"); }),
                  "cannot read NIR file 'empty.nir': not an HDF5 file");
  EXPECT_CONTAINS(message_of([] { frontend::nir::read_nir_image("input,lif\n", "net.nir"); }),
                  "not an HDF5 file");
  const std::string signature_only("\x89HDF\r\n\x1a\n", 8);
  EXPECT_CONTAINS(message_of([&] { frontend::nir::read_nir_image(signature_only, "cut.nir"); }),
                  "cannot read NIR file 'cut.nir': HDF5 cannot open it (truncated or damaged)");
}

}  // namespace
