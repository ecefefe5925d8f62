// Reading the fixed-point export file back into an ir::Graph (docs/fixed-point-export.md,
// "Reading it back"). Nothing from the file is used before it is checked: the container by
// frontend::read_safetensors, the metadata and the graph JSON here, entry by entry, and the
// graph they make by the IR verifier and the fixed-point attribute rules.
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "compiler/codegen/fixed_point_export.h"
#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"
#include "ir/shape_inference.h"
#include "ir/verifier.h"
#include "runtime/program_check.h"

namespace codegen {
namespace {

using nlohmann::json;

const std::string kRewrite = "; the file is damaged - export it again (compile --export-quant)";

class GraphReader {
 public:
  explicit GraphReader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw ir::Error("cannot read fixed-point file '" + path_ + "': " + where + ": " + what);
  }

  // The object `j` at `where` with exactly the fields `fields`, each present.
  void fields(const json& j, const std::string& where,
              std::initializer_list<const char*> names) const {
    if (!j.is_object()) fail(where, "is " + brief(j) + ", expected an object" + kRewrite);
    std::set<std::string> known;
    for (const char* name : names) {
      known.insert(name);
      if (!j.contains(name)) fail(where, std::string("has no \"") + name + "\"" + kRewrite);
    }
    for (const auto& [key, value] : j.items())
      if (!known.count(key))
        fail(where, "has the field \"" + key + "\", which version " + kFixedPointVersion +
                        " of the format does not have" + kRewrite);
  }

  std::string string(const json& j, const std::string& where) const {
    if (!j.is_string()) fail(where, "is " + brief(j) + ", expected a string" + kRewrite);
    return j.get<std::string>();
  }

  int64_t integer(const json& j, const std::string& where) const {
    const std::optional<int64_t> v = as_int64(j);
    if (!v) fail(where, "is " + brief(j) + ", expected an integer within int64" + kRewrite);
    return *v;
  }

  // A number, or "inf", "-inf", "nan" (JSON has no numbers for them).
  double real(const json& j, const std::string& where) const {
    if (j.is_number()) return j.get<double>();
    if (j.is_string()) {
      const std::string& s = j.get_ref<const std::string&>();
      if (s == "inf") return std::numeric_limits<double>::infinity();
      if (s == "-inf") return -std::numeric_limits<double>::infinity();
      if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    }
    fail(where, "is " + brief(j) + ", expected a number or \"inf\", \"-inf\", \"nan\"" + kRewrite);
  }

  const json& array(const json& j, const std::string& where) const {
    if (!j.is_array()) fail(where, "is " + brief(j) + ", expected a list" + kRewrite);
    return j;
  }

  ir::Shape shape(const json& j, const std::string& where) const {
    ir::Shape shape;
    for (size_t i = 0; i < array(j, where).size(); ++i) {
      const int64_t d = integer(j[i], fmt::format("{}[{}]", where, i));
      if (d < 0)
        fail(where, fmt::format("dimension {} is {}, a dimension is >= 0{}", i, d, kRewrite));
      shape.push_back(d);
    }
    return shape;
  }

  ir::AttrValue attr(const json& j, const std::string& where) const {
    if (!j.is_array() || j.size() != 2 || !j[0].is_string())
      fail(where, "is " + brief(j) + ", expected [type, value] with type one of \"bool\", "
                  "\"int\", \"float\", \"string\", \"ints\", \"floats\"" + kRewrite);
    const std::string type = j[0].get<std::string>();
    const json& v = j[1];
    if (type == "bool") {
      if (!v.is_boolean()) fail(where, "a bool attribute holds " + brief(v) + kRewrite);
      return v.get<bool>();
    }
    if (type == "int") return integer(v, where);
    if (type == "float") return real(v, where);
    if (type == "string") return string(v, where);
    if (type == "ints") {
      std::vector<int64_t> list;
      for (size_t i = 0; i < array(v, where).size(); ++i)
        list.push_back(integer(v[i], fmt::format("{}[{}]", where, i)));
      return list;
    }
    if (type == "floats") {
      std::vector<double> list;
      for (size_t i = 0; i < array(v, where).size(); ++i)
        list.push_back(real(v[i], fmt::format("{}[{}]", where, i)));
      return list;
    }
    fail(where, "has the attribute type \"" + type + "\"; the types are \"bool\", \"int\", "
                "\"float\", \"string\", \"ints\", \"floats\"" + kRewrite);
  }

  ir::ValueId value_id(const json& j, const std::string& where) const {
    const std::string name = string(j, where);
    const auto it = ids_.find(name);
    if (it == ids_.end())
      fail(where, "names the value '" + name + "', which \"values\" does not list" + kRewrite);
    return it->second;
  }

  std::vector<ir::ValueId> value_ids(const json& j, const std::string& where) const {
    std::vector<ir::ValueId> ids;
    for (size_t i = 0; i < array(j, where).size(); ++i)
      ids.push_back(value_id(j[i], fmt::format("{}[{}]", where, i)));
    return ids;
  }

  ir::Value value(const json& j, const std::string& where) const {
    fields(j, where, {"name", "shape", "domain", "timing", "unit"});
    ir::Value v;
    v.name = string(j["name"], where + ".name");
    v.shape = shape(j["shape"], where + ".shape");
    const std::string domain = string(j["domain"], where + ".domain");
    const std::string timing = string(j["timing"], where + ".timing");
    bool found = false;
    for (ir::Domain d : {ir::Domain::spike, ir::Domain::count, ir::Domain::real, ir::Domain::token})
      if (domain == ir::domain_name(d)) v.domain = d, found = true;
    if (!found)
      fail(where + ".domain", "is \"" + domain + "\"; the domains are spike, count, real, token" +
                                  kRewrite);
    found = false;
    for (ir::Timing t : {ir::Timing::timed, ir::Timing::fixed})
      if (timing == ir::timing_name(t)) v.timing = t, found = true;
    if (!found)
      fail(where + ".timing", "is \"" + timing + "\"; the timings are timed, fixed" + kRewrite);
    v.unit = real(j["unit"], where + ".unit");
    return v;
  }

  ir::Node node(const json& j, const std::string& where) const {
    fields(j, where, {"name", "op", "module", "inputs", "outputs", "params", "attrs"});
    ir::Node n;
    n.name = string(j["name"], where + ".name");
    const std::string at = where + " ('" + n.name + "')";
    const std::string op = string(j["op"], at + ".op");
    const std::optional<ir::Op> parsed = ir::op_from_name(op);
    if (!parsed) fail(at + ".op", "is \"" + op + "\", which is no op of docs/ir.md" + kRewrite);
    n.op = *parsed;
    n.module = string(j["module"], at + ".module");
    n.inputs = value_ids(j["inputs"], at + ".inputs");
    n.outputs = value_ids(j["outputs"], at + ".outputs");
    const json& params = j["params"];
    if (!params.is_object())
      fail(at + ".params", "is " + brief(params) + ", expected an object" + kRewrite);
    for (const auto& [role, key] : params.items())
      n.params[role] = string(key, at + ".params." + role);
    const json& attrs = j["attrs"];
    if (!attrs.is_object())
      fail(at + ".attrs", "is " + brief(attrs) + ", expected an object" + kRewrite);
    for (const auto& [key, value] : attrs.items())
      n.attrs.set(key, attr(value, at + ".attrs." + key));
    return n;
  }

  ir::Graph graph(const json& root) {
    const std::string where = "graph";
    fields(root, where, {"model", "timesteps", "inputs", "outputs", "values", "nodes"});
    ir::Graph g;
    g.model = string(root["model"], where + ".model");
    g.timesteps = integer(root["timesteps"], where + ".timesteps");
    const json& values = array(root["values"], where + ".values");
    for (size_t i = 0; i < values.size(); ++i) {
      const std::string at = fmt::format("{}.values[{}]", where, i);
      ir::Value v = value(values[i], at);
      if (!ids_.emplace(v.name, static_cast<ir::ValueId>(g.values.size())).second)
        fail(at, "names the value '" + v.name + "' a second time" + kRewrite);
      g.values.push_back(std::move(v));
    }
    const json& nodes = array(root["nodes"], where + ".nodes");
    for (size_t i = 0; i < nodes.size(); ++i)
      g.add_node(node(nodes[i], fmt::format("{}.nodes[{}]", where, i)));
    // add_node listed the input nodes' outputs; the file's order is the graph's.
    g.inputs = value_ids(root["inputs"], where + ".inputs");
    g.outputs = value_ids(root["outputs"], where + ".outputs");
    return g;
  }

  static std::optional<int64_t> as_int64(const json& j) {
    if (j.is_number_unsigned()) {
      const auto v = j.get<uint64_t>();
      if (v > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) return std::nullopt;
      return static_cast<int64_t>(v);
    }
    if (j.is_number_integer()) return j.get<int64_t>();
    return std::nullopt;
  }

  // A JSON value in a message: its text, shortened.
  static std::string brief(const json& j) {
    std::string text = j.dump(-1, ' ', false, json::error_handler_t::replace);
    if (text.size() > 60) text = text.substr(0, 57) + "...";
    return text;
  }

 private:
  std::string path_;
  std::map<std::string, ir::ValueId> ids_;
};

// Parses `text`, refusing an object that names a key twice (nlohmann would keep the last one).
json parse_graph_json(const GraphReader& reader, const std::string& text) {
  std::vector<std::set<std::string>> open;  // the keys seen, per object being parsed
  std::string duplicate;
  const json::parser_callback_t note = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) open.emplace_back();
    else if (event == json::parse_event_t::object_end && !open.empty()) open.pop_back();
    else if (event == json::parse_event_t::key && duplicate.empty() && !open.empty() &&
             !open.back().insert(parsed.get<std::string>()).second)
      duplicate = parsed.get<std::string>();
    return true;
  };
  json root;
  try {
    root = json::parse(text, note);
  } catch (const json::exception& e) {
    reader.fail("metadata \"graph\"",
                std::string("is not valid JSON (") + e.what() + ")" + kRewrite);
  }
  if (!duplicate.empty())
    reader.fail("metadata \"graph\"", "an object names \"" + duplicate + "\" twice" + kRewrite);
  return root;
}

// The storage types passes::quantize gives integer codes: weight codes i8 (up to 8 bits) or i32
// (16 bits), bias and cuba_lif state codes i64. Other parameters keep the checkpoint's dtype.
std::optional<ir::DType> code_dtype(const ir::Node& node, const std::string& role) {
  if (!node.attrs.get_bool("fixed_point", false)) return std::nullopt;
  const bool synaptic = node.op == ir::Op::conv2d || node.op == ir::Op::linear;
  if (!synaptic && node.op != ir::Op::cuba_lif) return std::nullopt;
  if (role == "weight" || role == "recurrent_weight") {
    if (!node.attrs.has("weight_bits")) return std::nullopt;  // the attribute rules report it
    return node.attrs.get_int("weight_bits") <= 8 ? ir::DType::i8 : ir::DType::i32;
  }
  if (role == "bias" || (node.op == ir::Op::cuba_lif &&
                         (role == "alpha_mem" || role == "alpha_syn" || role == "v_reset" ||
                          role == "v_threshold")))
    return ir::DType::i64;
  return std::nullopt;
}

// Moves the file's tensors into the graph: each named by a node, each key a node names present,
// integer codes in their storage type.
void take_params(const GraphReader& reader, ir::Graph& g,
                 std::map<std::string, ir::Tensor> tensors) {
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const ir::Node& n = g.nodes[i];
    for (const auto& [role, key] : n.params) {
      const std::string where = fmt::format("node {} '{}' parameter {}", i, n.name, role);
      const auto it = tensors.find(key);
      const auto taken = g.params.find(key);  // by an earlier node
      if (it == tensors.end() && taken == g.params.end())
        reader.fail(where, "the tensor '" + key + "' is not in the file" + kRewrite);
      const ir::Tensor& tensor = it != tensors.end() ? it->second : taken->second;
      const std::optional<ir::DType> expected = code_dtype(n, role);
      if (expected && tensor.dtype != *expected)
        reader.fail(where, fmt::format("the tensor '{}' is {}, but the codes of a fixed-point {} "
                                       "{} are {}{}",
                                       key, ir::dtype_name(tensor.dtype), ir::op_name(n.op), role,
                                       ir::dtype_name(*expected), kRewrite));
      if (it != tensors.end()) {
        g.params.emplace(key, std::move(it->second));
        tensors.erase(it);
      }
    }
  }
  if (!tensors.empty())
    reader.fail("tensor '" + tensors.begin()->first + "'",
                "no node names it; the file holds only the parameters nodes use" + kRewrite);
}

}  // namespace

ir::Graph read_fixed_point_export(const std::string& path) {
  frontend::Checkpoint file = frontend::read_safetensors(path);
  GraphReader reader(path);
  const auto meta = [&](const char* name) -> const std::string& {
    const auto it = file.metadata.find(name);
    if (it == file.metadata.end())
      reader.fail("metadata", std::string("has no \"") + name + "\"; this is not a fixed-point "
                  "export (compile --export-quant writes them)");
    return it->second;
  };
  if (meta("format") != kFixedPointFormat)
    reader.fail("metadata \"format\"", "is \"" + meta("format") + "\", not \"" +
                                           kFixedPointFormat + "\"; this is not a fixed-point "
                                           "export (compile --export-quant writes them)");
  if (meta("version") != kFixedPointVersion)
    reader.fail("metadata \"version\"", "is \"" + meta("version") + "\"; this neurotile reads "
                "version " + kFixedPointVersion + " - export the file again with this neurotile "
                "or read it with the one that wrote it");
  for (const auto& [name, value] : file.metadata)
    if (name != "format" && name != "version" && name != "graph")
      reader.fail("metadata \"" + name + "\"", std::string("is not part of version ") +
                                                 kFixedPointVersion + " of the format" + kRewrite);
  ir::Graph g = reader.graph(parse_graph_json(reader, meta("graph")));
  take_params(reader, g, std::move(file.tensors));
  try {
    runtime::check_graph_references(g);
    ir::verify(g);
    runtime::check_fixed_point_attributes(g);
  } catch (const ir::Error& e) {
    reader.fail("the graph it describes", e.what());
  }
  return g;
}

}  // namespace codegen
