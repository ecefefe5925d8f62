#include "ir/verifier.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <map>
#include <set>

#include <fmt/format.h>

#include "ir/error.h"
#include "ir/op_registry.h"
#include "ir/printer.h"
#include "ir/shape_inference.h"

namespace ir {
namespace {

using Problems = std::vector<std::string>;

// Whether x[0..n) are all finite, without a branch per element: the exponent bits of each element
// plus one exponent step carry into the top bit exactly when the exponent is all ones (an
// infinity or a NaN), so OR-ing those sums over a block tells whether the block holds one. The
// loop vectorises; a compile's verification reads every parameter once per stage.
bool all_finite(const double* x, size_t n) {
  constexpr uint64_t kExponent = 0x7ff0000000000000ull, kStep = 0x0010000000000000ull;
  uint64_t carried = 0;
  for (size_t i = 0; i < n; ++i) {
    uint64_t bits;
    std::memcpy(&bits, x + i, sizeof bits);
    carried |= (bits & kExponent) + kStep;
  }
  return (carried >> 63) == 0;
}

// The index of the first element of `data` that is not finite, or data.size().
size_t first_non_finite(const std::vector<double>& data) {
  constexpr size_t kBlock = 4096;
  for (size_t begin = 0; begin < data.size(); begin += kBlock) {
    const size_t n = std::min(kBlock, data.size() - begin);
    if (all_finite(data.data() + begin, n)) continue;
    for (size_t i = begin; i < begin + n; ++i)
      if (!std::isfinite(data[i])) return i;
  }
  return data.size();
}

bool valid_id(const Graph& graph, ValueId id) {
  return id >= 0 && static_cast<size_t>(id) < graph.values.size();
}

std::string value_label(const Graph& graph, ValueId id) {
  return "value %" + std::to_string(id) + " '" + graph.value(id).name + "'";
}

bool same_unit(double a, double b) {
  return a == b || std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b));
}

// Which node lists each value as an output.
std::vector<std::vector<int32_t>> producers_of(const Graph& graph) {
  std::vector<std::vector<int32_t>> producers(graph.values.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    for (ValueId id : graph.nodes[i].outputs)
      if (valid_id(graph, id)) producers[static_cast<size_t>(id)].push_back(static_cast<int32_t>(i));
  return producers;
}

void check_values(const Graph& graph, const std::vector<std::vector<int32_t>>& producers,
                  Problems& problems) {
  std::map<std::string, ValueId> names;
  for (size_t i = 0; i < graph.values.size(); ++i) {
    const auto id = static_cast<ValueId>(i);
    const Value& v = graph.values[i];
    if (v.name.empty()) problems.push_back("value %" + std::to_string(id) + " has no name");
    auto [it, fresh] = names.emplace(v.name, id);
    if (!fresh && !v.name.empty())
      problems.push_back(value_label(graph, id) + ": the name is also used by value %" +
                         std::to_string(it->second) + "; value names must be unique");
    const auto& by = producers[i];
    if (by.empty()) {
      problems.push_back(value_label(graph, id) +
                         " is produced by no node; remove it or add the node computing it");
    } else if (by.size() > 1) {
      problems.push_back(value_label(graph, id) + " is produced by " +
                         node_label(graph, graph.nodes[static_cast<size_t>(by[0])]) + " and " +
                         node_label(graph, graph.nodes[static_cast<size_t>(by[1])]) +
                         "; every value has exactly one producer");
    } else if (v.producer_node != by[0]) {
      problems.push_back(value_label(graph, id) + " records producer_node " +
                         std::to_string(v.producer_node) + " but node " + std::to_string(by[0]) +
                         " produces it; append nodes with Graph::add_node, which sets it");
    }
  }
}

// Inputs exist and come from earlier nodes; exactly one output that exists. False when the
// node cannot be inferred.
bool check_wiring(const Graph& graph, size_t index,
                  const std::vector<std::vector<int32_t>>& producers, Problems& problems) {
  const Node& node = graph.nodes[index];
  const std::string label = node_label(graph, node);
  bool ok = true;
  if (node.outputs.size() != 1) {
    problems.push_back(label + ": has " + std::to_string(node.outputs.size()) +
                       " outputs; every op produces exactly one value");
    ok = false;
  }
  for (ValueId id : node.outputs)
    if (!valid_id(graph, id)) {
      problems.push_back(label + ": output %" + std::to_string(id) + " does not exist (the graph has " +
                         std::to_string(graph.values.size()) + " values)");
      ok = false;
    }
  if (node.op == Op::input && !node.inputs.empty()) {
    problems.push_back(label + ": an input node takes no inputs, it has " +
                       std::to_string(node.inputs.size()));
    ok = false;
  }
  for (size_t i = 0; i < node.inputs.size(); ++i) {
    const ValueId id = node.inputs[i];
    if (!valid_id(graph, id)) {
      problems.push_back(label + ": input " + std::to_string(i) + " refers to value %" +
                         std::to_string(id) + ", which does not exist (the graph has " +
                         std::to_string(graph.values.size()) + " values)");
      ok = false;
      continue;
    }
    const auto& by = producers[static_cast<size_t>(id)];
    if (by.empty()) {
      ok = false;  // check_values reports the value
    } else if (static_cast<size_t>(by[0]) >= index) {
      problems.push_back(label + ": input " + std::to_string(i) + " " + value_label(graph, id) +
                         " is produced by node " + std::to_string(by[0]) +
                         ", which does not come before it; nodes must be in topological order "
                         "(a cycle, or a pass that appended a node too late)");
      ok = false;
    }
  }
  return ok;
}

void check_inferred(const Graph& graph, const Node& node, Problems& problems) {
  InferredValue want;
  try {
    want = infer_output(graph, node);
  } catch (const Error& e) {
    problems.push_back(e.what());
    return;
  }
  const ValueId id = node.outputs[0];
  const Value& got = graph.value(id);
  const bool unit_ok = got.domain == Domain::count ? same_unit(got.unit, want.unit)
                                                   : got.unit == 1.0;
  if (got.shape == want.shape && got.domain == want.domain && got.timing == want.timing &&
      unit_ok)
    return;
  problems.push_back(node_label(graph, node) + ": output " + value_label(graph, id) +
                     " is stored as " + type_text(got.shape, got.domain, got.timing, got.unit) +
                     " but " + op_name(node.op) + " makes " +
                     type_text(want.shape, want.domain, want.timing, want.unit) +
                     "; create the value with add_op or correct it");
}

// The elements of a constant fit its declared domain.
void check_constant(const Graph& graph, const Node& node, Problems& problems) {
  auto key = node.params.find("value");
  if (key == node.params.end() || !graph.params.count(key->second)) return;
  const Tensor& t = graph.params.at(key->second);
  const Value& out = graph.value(node.outputs[0]);
  if (out.domain == Domain::real) return;  // any finite element fits (check_params)
  for (size_t i = 0; i < t.data.size(); ++i) {
    const double x = t.data[i];
    const double n = out.domain == Domain::count ? x / out.unit : x;
    bool fits = true;
    const char* rule = "";
    if (out.domain == Domain::spike) {
      fits = x == 0.0 || x == 1.0;
      rule = "0 or 1";
    } else if (out.domain == Domain::count || out.domain == Domain::token) {
      fits = n >= 0 && std::abs(n - std::round(n)) <= 1e-9 * std::max(1.0, std::abs(n));
      rule = out.domain == Domain::count ? "n * unit with n a non-negative integer"
                                         : "a non-negative integer id";
    }
    if (!fits) {
      problems.push_back(node_label(graph, node) + ": parameter '" + key->second + "' element " +
                         std::to_string(i) + " = " + fmt::format("{}", x) + " is not " + rule +
                         " as its " + domain_name(out.domain) +
                         " domain requires; fix the data or the 'domain' attribute");
      return;
    }
  }
}

// A key mask given as a constant (input `index`) must be 0/1.
void check_constant_mask(const Graph& graph, const Node& node, size_t index, Problems& problems) {
  if (node.inputs.size() <= index) return;
  const Value& mask = graph.value(node.inputs[index]);
  if (mask.producer_node < 0 || static_cast<size_t>(mask.producer_node) >= graph.nodes.size())
    return;
  const Node& source = graph.nodes[static_cast<size_t>(mask.producer_node)];
  if (source.op != Op::constant) return;
  auto key = source.params.find("value");
  if (key == source.params.end() || !graph.params.count(key->second)) return;
  for (double x : graph.params.at(key->second).data)
    if (x != 0.0 && x != 1.0) {
      problems.push_back(node_label(graph, node) + ": the key mask '" + mask.name +
                         "' is a constant holding " + fmt::format("{}", x) +
                         "; a key mask holds only 0 and 1");
      return;
    }
}

void check_running_var(const Graph& graph, const Node& node, Problems& problems) {
  auto key = node.params.find("running_var");
  if (key == node.params.end() || !graph.params.count(key->second)) return;
  for (double v : graph.params.at(key->second).data)
    if (v < 0) {
      problems.push_back(node_label(graph, node) + ": parameter '" + key->second +
                         "' (running_var) holds " + fmt::format("{}", v) +
                         "; a variance is >= 0");
      return;
    }
}

void check_contents(const Graph& graph, const Node& node, Problems& problems) {
  if (node.op == Op::constant) check_constant(graph, node, problems);
  if (node.op == Op::key_mask || node.op == Op::wta_topk)
    check_constant_mask(graph, node, 1, problems);
  if (node.op == Op::kv_matmul) check_constant_mask(graph, node, 2, problems);
  if (node.op == Op::batchnorm) check_running_var(graph, node, problems);
}

void check_params(const Graph& graph, Problems& problems) {
  std::map<std::string, size_t> first_user;
  for (size_t i = 0; i < graph.nodes.size(); ++i)
    for (const auto& [role, key] : graph.nodes[i].params) first_user.emplace(key, i);
  for (const auto& [key, index] : first_user) {
    auto it = graph.params.find(key);
    if (it == graph.params.end()) continue;  // the node's inference reports it
    const Tensor& t = it->second;
    const std::string label = "parameter '" + key + "' (used by " +
                              node_label(graph, graph.nodes[index]) + ")";
    bool shape_ok = std::all_of(t.shape.begin(), t.shape.end(), [](int64_t d) { return d >= 0; });
    if (!shape_ok || static_cast<int64_t>(t.data.size()) != numel(t.shape)) {
      problems.push_back(label + ": shape " + shape_string(t.shape) + " does not match its " +
                         std::to_string(t.data.size()) + " elements");
      continue;
    }
    const size_t i = first_non_finite(t.data);
    if (i < t.data.size())
      problems.push_back(label + ": element " + std::to_string(i) + " is " +
                         fmt::format("{}", t.data[i]) + "; parameters must be finite");
  }
}

void check_graph_io(const Graph& graph, Problems& problems) {
  std::set<ValueId> listed;
  for (ValueId id : graph.inputs) {
    if (!valid_id(graph, id)) {
      problems.push_back("graph input %" + std::to_string(id) + " does not exist");
      continue;
    }
    if (!listed.insert(id).second)
      problems.push_back("graph input " + value_label(graph, id) + " is listed twice");
    const ValueId p = graph.value(id).producer_node;
    if (p < 0 || static_cast<size_t>(p) >= graph.nodes.size() ||
        graph.nodes[static_cast<size_t>(p)].op != Op::input)
      problems.push_back("graph input " + value_label(graph, id) +
                         " is not produced by an input node");
  }
  for (const Node& node : graph.nodes)
    if (node.op == Op::input)
      for (ValueId id : node.outputs)
        if (valid_id(graph, id) && !listed.count(id))
          problems.push_back(node_label(graph, node) + ": its value is missing from the graph's "
                             "inputs; create input nodes with Graph::add_node or add_input");
  if (graph.outputs.empty())
    problems.push_back("the graph has no outputs; list the values it computes in Graph::outputs");
  for (ValueId id : graph.outputs)
    if (!valid_id(graph, id))
      problems.push_back("graph output %" + std::to_string(id) + " does not exist (the graph has " +
                         std::to_string(graph.values.size()) + " values)");
}

}  // namespace

std::vector<std::string> verify_all(const Graph& graph) {
  Problems problems;
  if (graph.timesteps < 1)
    problems.push_back("the graph has timesteps = " + std::to_string(graph.timesteps) +
                       "; it needs T >= 1");
  const auto producers = producers_of(graph);
  check_values(graph, producers, problems);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    if (!check_wiring(graph, i, producers, problems)) continue;
    const size_t before = problems.size();
    check_inferred(graph, graph.nodes[i], problems);
    if (problems.size() == before) check_contents(graph, graph.nodes[i], problems);
  }
  check_graph_io(graph, problems);
  check_params(graph, problems);
  return problems;
}

void verify(const Graph& graph) {
  const Problems problems = verify_all(graph);
  if (problems.empty()) return;
  std::string message = "invalid graph '" + graph.model + "': " + problems.front();
  if (problems.size() > 1)
    message += " (and " + std::to_string(problems.size() - 1) + " more problem" +
               (problems.size() > 2 ? "s" : "") + "; verify_all lists them)";
  throw Error(message);
}

std::string synaptic_kind(const Graph& graph, const Node& node) {
  size_t driver = 0;
  switch (op_info(node.op).driver.value) {
    case Driver::none: return "";
    case Driver::first_input: break;  // x; q (qk_matmul, q_kv_matmul); k (kv_matmul)
    case Driver::spike_scores_else_values:
      // A 0/1 score mask gates which value rows are summed (events(s) · c); otherwise the
      // value events are what is accumulated (events(v) · Nq).
      if (!node.inputs.empty() && valid_id(graph, node.inputs[0]) &&
          graph.value(node.inputs[0]).domain != Domain::spike)
        driver = 1;
      break;
  }
  if (driver >= node.inputs.size() || !valid_id(graph, node.inputs[driver]))
    throw Error(node_label(graph, node) + ": input " + std::to_string(driver) +
                " does not exist, so its work cannot be counted");
  const Value& x = graph.value(node.inputs[driver]);
  if (x.domain == Domain::token)
    throw Error(node_label(graph, node) + ": input '" + x.name +
                "' holds token ids, which no synaptic op accumulates");
  return x.domain == Domain::real ? "MAC" : "AC";
}

}  // namespace ir
