#include "tools/value_io.h"

#include <map>

#include "compiler/frontend/checkpoint.h"
#include "ir/error.h"

namespace tools {

void require_value(const ir::Graph& graph, const std::string& name) {
  if (graph.find_value(name) >= 0) return;
  std::vector<std::string> names;
  for (const ir::Value& v : graph.values) names.push_back(v.name);
  std::string hint;
  for (const std::string& n : frontend::closest_names(name, names)) hint += "\n  " + n;
  throw ir::Error("the graph has no value '" + name + "'; closest names:" + hint +
                  "\n(`neurotile compile --dump-ir` lists every value)");
}

void write_dump(const std::string& path, const ir::Graph& graph, const ir::RunResult& result,
                const std::vector<std::string>& names, ir::Precision precision) {
  std::map<std::string, ir::Tensor> tensors;
  for (const std::string& name : names) {
    const ir::Trace& trace = result.values.at(name);
    ir::Tensor t;
    t.dtype = precision == ir::Precision::f64 ? ir::DType::f64 : ir::DType::f32;
    t.shape = trace.shape;
    if (trace.timing == ir::Timing::timed) t.shape.insert(t.shape.begin(), graph.timesteps);
    for (const auto& step : trace.steps) t.data.insert(t.data.end(), step.begin(), step.end());
    tensors.emplace(name, std::move(t));
  }
  frontend::write_safetensors(path, tensors, {{"format", "neurotile-values-1"}});
}

std::pair<std::string, ir::Trace> read_feed(const ir::Graph& graph, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == spec.size())
    throw ir::Error("--feed takes NAME=FILE.safetensors, not '" + spec + "'");
  const std::string name = spec.substr(0, eq), file = spec.substr(eq + 1);
  require_value(graph, name);
  const ir::Value& value = graph.value(graph.find_value(name));
  const frontend::Checkpoint c = frontend::read_safetensors(file);
  const ir::Tensor* t = nullptr;
  if (auto it = c.tensors.find(name); it != c.tensors.end()) t = &it->second;
  else if (c.tensors.size() == 1) t = &c.tensors.begin()->second;
  else throw ir::Error("'" + file + "' has no tensor named '" + name + "'");
  ir::Shape expected = value.shape;
  const bool timed = value.timing == ir::Timing::timed;
  if (timed) expected.insert(expected.begin(), graph.timesteps);
  if (t->shape != expected)
    throw ir::Error("--feed " + name + ": the file holds " + ir::shape_string(t->shape) +
                    " but the value is " + ir::shape_string(expected) +
                    (timed ? " ([T, ...]: it is timed)" : ""));
  ir::Trace trace;
  trace.shape = value.shape;
  trace.timing = value.timing;
  const size_t step = static_cast<size_t>(ir::numel(value.shape));
  const size_t steps = timed ? static_cast<size_t>(graph.timesteps) : 1;
  for (size_t s = 0; s < steps; ++s)
    trace.steps.emplace_back(t->data.begin() + static_cast<std::ptrdiff_t>(s * step),
                             t->data.begin() + static_cast<std::ptrdiff_t>((s + 1) * step));
  return {name, std::move(trace)};
}

}  // namespace tools
