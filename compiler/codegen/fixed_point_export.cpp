// Writing the fixed-point export file (docs/fixed-point-export.md): the graph as JSON metadata,
// the parameters as the file's tensors, through frontend::write_safetensors.
#include "compiler/codegen/fixed_point_export.h"

#include <cmath>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"
#include "ir/shape_inference.h"

namespace codegen {
namespace {

using Json = nlohmann::ordered_json;

// safetensors readers (the reference one and ours) refuse headers above 100 MiB.
constexpr uint64_t kMaxHeaderBytes = uint64_t{100} << 20;

// A double as JSON: the number (nlohmann writes the shortest text that reads back to the same
// double), or "inf", "-inf", "nan", which JSON has no numbers for.
Json float_json(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

// An attribute as [type, value], so that empty lists and whole-number floats keep their type.
Json attr_json(const ir::AttrValue& value) {
  return std::visit(
      [](const auto& v) -> Json {
        using T = std::decay_t<decltype(v)>;
        if constexpr (std::is_same_v<T, bool>) return Json::array({"bool", v});
        else if constexpr (std::is_same_v<T, int64_t>) return Json::array({"int", v});
        else if constexpr (std::is_same_v<T, double>) return Json::array({"float", float_json(v)});
        else if constexpr (std::is_same_v<T, std::string>) return Json::array({"string", v});
        else if constexpr (std::is_same_v<T, std::vector<int64_t>>)
          return Json::array({"ints", v});
        else {
          Json list = Json::array();
          for (double d : v) list.push_back(float_json(d));
          return Json::array({"floats", std::move(list)});
        }
      },
      value);
}

const std::string& value_name(const ir::Graph& graph, ir::ValueId id, const std::string& where) {
  if (id < 0 || static_cast<size_t>(id) >= graph.values.size())
    throw ir::Error(fmt::format("cannot export the fixed-point graph: {} refers to value id {}, "
                                "which the graph (of {} values) does not have",
                                where, id, graph.values.size()));
  return graph.value(id).name;
}

Json name_list(const ir::Graph& graph, const std::vector<ir::ValueId>& ids,
               const std::string& where) {
  Json list = Json::array();
  for (ir::ValueId id : ids) list.push_back(value_name(graph, id, where));
  return list;
}

// The checks a graph must pass before its file is written: every parameter a node names is in
// the graph, every parameter of the graph is named by a node, and every element is finite.
void check_params(const std::string& path, const ir::Graph& fixed) {
  const std::string prefix = "cannot write fixed-point file '" + path + "': ";
  std::set<std::string> named;
  for (const ir::Node& node : fixed.nodes)
    for (const auto& [role, key] : node.params) {
      if (!fixed.params.count(key))
        throw ir::Error(prefix + "node '" + node.name + "' names parameter '" + key + "' (" +
                        role + "), which the graph does not hold; export a verified graph");
      named.insert(key);
    }
  for (const auto& [key, tensor] : fixed.params) {
    if (!named.count(key))
      throw ir::Error(prefix + "parameter '" + key + "' is named by no node; the file holds only "
                      "parameters that nodes use - remove it from the graph (passes::dce)");
    for (size_t i = 0; i < tensor.data.size(); ++i)
      if (!std::isfinite(tensor.data[i]))
        throw ir::Error(fmt::format("{}parameter '{}' holds {} at flat index {}; parameters must "
                                    "be finite",
                                    prefix, key, tensor.data[i], i));
  }
}

// The byte size of the header write_safetensors will write for these tensors and metadata
// (before its padding to 8): the same JSON object, without the data.
uint64_t header_bytes(const ir::Graph& fixed, const std::map<std::string, std::string>& metadata) {
  Json header = Json::object();
  Json meta = Json::object();
  for (const auto& [name, value] : metadata) meta[name] = value;
  header["__metadata__"] = std::move(meta);
  uint64_t offset = 0;
  for (const auto& [key, tensor] : fixed.params) {
    // The elements held (write_safetensors refuses a shape that does not match them).
    const uint64_t bytes =
        tensor.data.size() * static_cast<uint64_t>(ir::dtype_bytes(tensor.dtype));
    header[key] = {{"dtype", ir::dtype_name(tensor.dtype)},
                   {"shape", tensor.shape},
                   {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  // Replacing invalid UTF-8 only sizes such a name: write_safetensors refuses it, naming it.
  return header.dump(-1, ' ', false, Json::error_handler_t::replace).size();
}

}  // namespace

std::string fixed_point_graph_json(const ir::Graph& fixed) {
  Json values = Json::array();
  for (const ir::Value& v : fixed.values)
    values.push_back({{"name", v.name},
                      {"shape", v.shape},
                      {"domain", ir::domain_name(v.domain)},
                      {"timing", ir::timing_name(v.timing)},
                      {"unit", float_json(v.unit)}});
  Json nodes = Json::array();
  for (size_t i = 0; i < fixed.nodes.size(); ++i) {
    const ir::Node& n = fixed.nodes[i];
    const std::string where = fmt::format("node {} '{}'", i, n.name);
    Json params = Json::object();
    for (const auto& [role, key] : n.params) params[role] = key;
    Json attrs = Json::object();
    for (const auto& [key, value] : n.attrs.all()) attrs[key] = attr_json(value);
    nodes.push_back({{"name", n.name},
                     {"op", ir::op_name(n.op)},
                     {"module", n.module},
                     {"inputs", name_list(fixed, n.inputs, where + " input")},
                     {"outputs", name_list(fixed, n.outputs, where + " output")},
                     {"params", std::move(params)},
                     {"attrs", std::move(attrs)}});
  }
  Json graph = {{"model", fixed.model},
                {"timesteps", fixed.timesteps},
                {"inputs", name_list(fixed, fixed.inputs, "a graph input")},
                {"outputs", name_list(fixed, fixed.outputs, "a graph output")},
                {"values", std::move(values)},
                {"nodes", std::move(nodes)}};
  try {
    return graph.dump();
  } catch (const nlohmann::json::exception& e) {
    throw ir::Error(std::string("cannot export the fixed-point graph: a name or string "
                                "attribute is not valid UTF-8, which JSON requires (") +
                    e.what() + "); rename it");
  }
}

void write_fixed_point_export(const std::string& path, const ir::Graph& fixed) {
  check_params(path, fixed);
  std::map<std::string, std::string> metadata = {{"format", kFixedPointFormat},
                                                 {"version", kFixedPointVersion}};
  try {
    metadata["graph"] = fixed_point_graph_json(fixed);
  } catch (const ir::Error& e) {
    throw ir::Error("cannot write fixed-point file '" + path + "': " + e.what());
  }
  const uint64_t bytes = header_bytes(fixed, metadata);
  if (bytes > kMaxHeaderBytes)
    throw ir::Error(fmt::format("cannot write fixed-point file '{}': its header (the graph JSON "
                                "and {} tensor entries) would be {} bytes, more than the 100 MiB "
                                "safetensors readers accept; export a smaller model",
                                path, fixed.params.size(), bytes));
  frontend::write_safetensors(path, fixed.params, metadata);
}

}  // namespace codegen
