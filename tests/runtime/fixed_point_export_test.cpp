// The fixed-point export file (compiler/codegen/fixed_point_export.h): tiny's fixed-point graph
// written and read back is the same graph and computes the same outputs; the same graph gives
// the same bytes; what cannot be written or read is refused naming the file and the entry.
#include "compiler/codegen/fixed_point_export.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"
#include "ir/interpreter.h"
#include "ir/printer.h"
#include "tests/test_paths.h"
#include "tests/testing.h"
#include "tests/tiny_model.h"

namespace {

using testing_helpers::message_of;
using testing_helpers::read_file;

const std::string& dir() {
  static const std::string d = testing_paths::temp_dir("fixed-point-export");
  return d;
}

// tiny's fixed-point graph exported once.
const std::string& tiny_file() {
  static const std::string path = [] {
    const std::string p = dir() + "/tiny-fixed.safetensors";
    codegen::write_fixed_point_export(p, tiny_model::tiny_fixed_graph());
    return p;
  }();
  return path;
}

// tiny's file with `change` applied to its tensors and metadata, written as `name`.
std::string damaged(const std::string& name,
                    const std::function<void(frontend::Checkpoint&)>& change) {
  frontend::Checkpoint file = frontend::read_safetensors(tiny_file());
  change(file);
  const std::string path = dir() + "/" + name;
  frontend::write_safetensors(path, file.tensors, file.metadata);
  return path;
}

// The same with the graph JSON changed.
std::string damaged_graph(const std::string& name,
                          const std::function<void(nlohmann::json&)>& change) {
  return damaged(name, [&](frontend::Checkpoint& file) {
    nlohmann::json graph = nlohmann::json::parse(file.metadata.at("graph"));
    change(graph);
    file.metadata["graph"] = graph.dump();
  });
}

std::string read_error(const std::string& path) {
  return message_of([&] { codegen::read_fixed_point_export(path); });
}

// The index of the first fixed-point linear node in the graph JSON.
size_t first_linear(const nlohmann::json& graph) {
  for (size_t i = 0; i < graph["nodes"].size(); ++i)
    if (graph["nodes"][i]["op"] == "linear") return i;
  ADD_FAILURE() << "tiny has no linear node";
  return 0;
}

TEST(FixedPointExport, ReadsBackToTheSameGraphThatComputesTheSameOutputs) {
  const ir::Graph& fixed = tiny_model::tiny_fixed_graph();
  const ir::Graph read = codegen::read_fixed_point_export(tiny_file());
  EXPECT_EQ(ir::print(read), ir::print(fixed));
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  const ir::RunResult want = ir::run(fixed, tiny_model::tiny_observation(), options);
  const ir::RunResult got = ir::run(read, tiny_model::tiny_observation(), options);
  ASSERT_EQ(got.values.size(), want.values.size());
  for (const auto& [name, trace] : want.values) {
    ASSERT_TRUE(got.values.count(name)) << name;
    EXPECT_EQ(got.values.at(name).steps, trace.steps) << name;  // bit for bit
  }
}

TEST(FixedPointExport, HoldsEveryParameterWithItsDtypeAndTheSameGraphGivesTheSameBytes) {
  const frontend::Checkpoint file = frontend::read_safetensors(tiny_file());
  EXPECT_EQ(file.metadata.at("format"), "neurotile-fixed-point");
  EXPECT_EQ(file.metadata.at("version"), "1");
  const ir::Graph& fixed = tiny_model::tiny_fixed_graph();
  ASSERT_EQ(file.tensors.size(), fixed.params.size());
  for (const auto& [key, tensor] : fixed.params) {
    ASSERT_TRUE(file.tensors.count(key)) << key;
    EXPECT_EQ(file.tensors.at(key).dtype, tensor.dtype) << key;
    EXPECT_EQ(file.tensors.at(key).shape, tensor.shape) << key;
    EXPECT_EQ(file.tensors.at(key).data, tensor.data) << key;
  }
  // Attributes are typed pairs: a whole-number float stays a float.
  const nlohmann::json graph = nlohmann::json::parse(file.metadata.at("graph"));
  const nlohmann::json& attrs = graph["nodes"][first_linear(graph)]["attrs"];
  EXPECT_EQ(attrs["fixed_point"], nlohmann::json::parse(R"(["bool", true])"));
  EXPECT_EQ(attrs["membrane_bits"][0], "int");
  EXPECT_EQ(attrs["weight_scale"][0], "floats");
  EXPECT_EQ(attrs["requant_multiplier"][0], "ints");
  // The same graph gives the same bytes.
  const std::string again = dir() + "/again.safetensors";
  codegen::write_fixed_point_export(again, tiny_model::tiny_fixed_graph());
  EXPECT_EQ(read_file(again), read_file(tiny_file()));
}

TEST(FixedPointExport, NonFiniteFloatAttributesRoundTripAsStrings) {
  ir::Graph g = tiny_model::tiny_fixed_graph();
  g.nodes.back().attrs.set("probe_inf", -std::numeric_limits<double>::infinity());
  g.nodes.back().attrs.set("probe_list",
                           std::vector<double>{std::numeric_limits<double>::quiet_NaN(), 2.0});
  const std::string text = codegen::fixed_point_graph_json(g);
  EXPECT_NE(text.find(R"("probe_inf":["float","-inf"])"), std::string::npos);
  EXPECT_NE(text.find(R"("probe_list":["floats",["nan",2.0]])"), std::string::npos);
  const std::string path = dir() + "/probes.safetensors";
  codegen::write_fixed_point_export(path, g);
  const ir::Graph read = codegen::read_fixed_point_export(path);
  EXPECT_EQ(ir::print(read), ir::print(g));
}

TEST(FixedPointExport, RefusesANonFiniteOrUnnamedParameterOrACodeItsDtypeCannotHold) {
  ir::Graph g = tiny_model::tiny_fixed_graph();
  std::string key;
  for (const auto& [k, tensor] : g.params)
    if (tensor.data.size() >= 2 && key.empty()) key = k;
  ASSERT_FALSE(key.empty());
  g.params.at(key).data[1] = std::numeric_limits<double>::infinity();
  const std::string path = dir() + "/nonfinite.safetensors";
  const std::string error = message_of([&] { codegen::write_fixed_point_export(path, g); });
  EXPECT_CONTAINS(error, "'" + path + "'");
  EXPECT_CONTAINS(error, "parameter '" + key + "' holds inf at flat index 1");
  EXPECT_FALSE(std::filesystem::exists(path));

  g = tiny_model::tiny_fixed_graph();
  g.params["orphan"] = ir::make_tensor({2}, 1.0);
  EXPECT_CONTAINS(message_of([&] { codegen::write_fixed_point_export(path, g); }),
                  "parameter 'orphan' is named by no node");
  g.params.erase("orphan");
  for (auto& [code_key, tensor] : g.params)
    if (tensor.dtype == ir::DType::i8) {
      tensor.data[0] = 300;
      EXPECT_CONTAINS(message_of([&] { codegen::write_fixed_point_export(path, g); }),
                      "tensor '" + code_key + "' (I8): value 300 at flat index 0");
      break;
    }
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(FixedPointExport, RefusesADamagedFileNamingTheFileAndTheEntry) {
  const std::string other = damaged("other-format.safetensors", [](frontend::Checkpoint& f) {
    f.metadata["format"] = "neurotile-vla-1";
  });
  const std::string other_error = read_error(other);
  EXPECT_CONTAINS(other_error, "cannot read fixed-point file '" + other + "'");
  EXPECT_CONTAINS(other_error, "metadata \"format\": is \"neurotile-vla-1\"");
  const std::string newer = damaged("version-2.safetensors", [](frontend::Checkpoint& f) {
    f.metadata["version"] = "2";
  });
  EXPECT_CONTAINS(read_error(newer),
                  "metadata \"version\": is \"2\"; this neurotile reads version 1");
  const std::string none = damaged("no-format.safetensors", [](frontend::Checkpoint& f) {
    f.metadata.erase("format");
  });
  EXPECT_CONTAINS(read_error(none), "metadata: has no \"format\"");

  const std::string bad = damaged("bad-json.safetensors", [](frontend::Checkpoint& f) {
    f.metadata["graph"].pop_back();
  });
  EXPECT_CONTAINS(read_error(bad), "metadata \"graph\": is not valid JSON");
  const std::string no_nodes = damaged_graph("no-nodes.safetensors",
                                             [](nlohmann::json& g) { g.erase("nodes"); });
  EXPECT_CONTAINS(read_error(no_nodes), "graph: has no \"nodes\"");
  const std::string typed = damaged_graph("bad-attr.safetensors", [](nlohmann::json& g) {
    g["nodes"][first_linear(g)]["attrs"]["requant_shift"] = {"int", 3.5};
  });
  EXPECT_CONTAINS(read_error(typed), ".attrs.requant_shift: is 3.5, expected an integer");
  const std::string unknown = damaged_graph("bad-value.safetensors", [](nlohmann::json& g) {
    g["nodes"][first_linear(g)]["inputs"][0] = "no.such.value";
  });
  EXPECT_CONTAINS(read_error(unknown),
                  "names the value 'no.such.value', which \"values\" does not list");
  const std::string op = damaged_graph("bad-op.safetensors", [](nlohmann::json& g) {
    g["nodes"][first_linear(g)]["op"] = "linearr";
  });
  EXPECT_CONTAINS(read_error(op), ".op: is \"linearr\", which is no op");

  const nlohmann::json graph =
      nlohmann::json::parse(frontend::read_safetensors(tiny_file()).metadata.at("graph"));
  const std::string weight = graph["nodes"][first_linear(graph)]["params"]["weight"];
  const std::string missing = damaged("missing.safetensors", [&](frontend::Checkpoint& f) {
    f.tensors.erase(weight);
  });
  EXPECT_CONTAINS(read_error(missing),
                  "parameter weight: the tensor '" + weight + "' is not in the file");
  const std::string extra = damaged("extra.safetensors", [](frontend::Checkpoint& f) {
    f.tensors["stray"] = ir::make_tensor({1}, 0.0);
  });
  EXPECT_CONTAINS(read_error(extra), "tensor 'stray': no node names it");
  const std::string wide = damaged("wrong-dtype.safetensors", [&](frontend::Checkpoint& f) {
    f.tensors.at(weight).dtype = ir::DType::i32;
  });
  EXPECT_CONTAINS(read_error(wide), "the tensor '" + weight + "' is I32, but the codes of a "
                                    "fixed-point linear weight are I8");
  const std::string shape = damaged("wrong-shape.safetensors", [&](frontend::Checkpoint& f) {
    ir::Tensor& w = f.tensors.at(weight);
    w.shape = {w.numel()};
  });
  const std::string shape_error = read_error(shape);
  const int64_t elements = tiny_model::tiny_fixed_graph().param(weight).numel();
  EXPECT_CONTAINS(shape_error, "the graph it describes: invalid graph 'tiny': node");
  EXPECT_CONTAINS(shape_error, "parameter weight '" + weight + "' [" + std::to_string(elements) +
                                   "] must be [out, in]");

  const std::string bytes = read_file(tiny_file());
  const std::string path = dir() + "/truncated.safetensors";
  std::ofstream(path, std::ios::binary) << bytes.substr(0, bytes.size() - 100);
  const std::string error = read_error(path);
  EXPECT_CONTAINS(error, path);
  EXPECT_CONTAINS(error, "truncated");
}

}  // namespace
