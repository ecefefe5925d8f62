#include "compiler/passes/real_ranges.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <utility>

#include "compiler/passes/side_by_side.h"

namespace passes {
namespace {

void fold(double& m, const std::vector<double>& data) {
  for (double x : data) m = std::max(m, std::abs(x));
}

}  // namespace

ir::RunResult run_recording_ranges(const ir::Graph& graph, const ir::Inputs& inputs,
                                   ir::RunOptions options, RealRanges* ranges) {
  options.precision = ir::Precision::f64;
  const ir::Inputs bound = ir::select_inputs(graph, inputs);
  ir::Interpreter interpreter(graph, std::move(options));
  interpreter.bind(bound);
  for (int32_t i = 0; i < static_cast<int32_t>(graph.nodes.size()); ++i) {
    interpreter.run_node(i);
    if (!ranges) continue;
    const ir::Node& node = graph.nodes[static_cast<size_t>(i)];
    const ir::ValueId out = node.outputs.at(0);
    const ir::Value& v = graph.value(out);
    // A node's output is held until its last reader has run, so it is still here.
    if (node.op == ir::Op::input || v.domain != ir::Domain::real || !interpreter.ready(out))
      continue;
    for (const std::vector<double>& step : interpreter.value(out).steps)
      fold(ranges->max_abs[v.name], step);
  }
  if (ranges) {
    // Bound inputs are not computed: measure them from the observation.
    for (const auto& [name, tensor] : bound) {
      const ir::ValueId id = graph.find_value(name);
      if (id >= 0 && graph.value(id).domain == ir::Domain::real)
        fold(ranges->max_abs[name], tensor.data);
    }
    ++ranges->observations;
  }
  return interpreter.finish();
}

void merge_ranges(RealRanges& into, const RealRanges& part) {
  for (const auto& [name, m] : part.max_abs) {
    double& to = into.max_abs[name];
    to = std::max(to, m);
  }
  into.observations += part.observations;
}

RealRanges measure_real_ranges(const ir::Graph& graph,
                               const std::vector<ir::Inputs>& observations) {
  std::vector<RealRanges> parts(observations.size());
  std::vector<std::function<void()>> runs;
  for (size_t i = 0; i < observations.size(); ++i)
    runs.push_back([&, i] { run_recording_ranges(graph, observations[i], {}, &parts[i]); });
  run_side_by_side(runs);
  RealRanges ranges;
  for (const RealRanges& part : parts) merge_ranges(ranges, part);
  return ranges;
}

}  // namespace passes
