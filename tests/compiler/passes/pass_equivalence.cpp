#include "tests/compiler/passes/pass_equivalence.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "compiler/frontend/vla_builder.h"
#include "ir/verifier.h"

namespace pass_testing {

const ir::Graph& tiny_graph(uint64_t seed) {
  static std::map<uint64_t, std::unique_ptr<ir::Graph>> built;
  auto& slot = built[seed];
  if (!slot) {
    const auto config = frontend::load_model_config("tiny");
    const auto synthetic =
        frontend::make_synthetic_checkpoint(config, seed, 1, frontend::SieForm::fused);
    const frontend::Checkpoint checkpoint =
        frontend::in_memory_checkpoint("synthetic tiny", synthetic.tensors, synthetic.metadata);
    frontend::CheckpointParams params(checkpoint);
    slot = std::make_unique<ir::Graph>(frontend::build_model(config, params));
    ir::verify(*slot);
  }
  return *slot;
}

std::vector<ir::Inputs> tiny_inputs(const ir::Graph& graph, uint64_t seed) {
  std::vector<ir::Inputs> inputs =
      frontend::calibration_inputs(frontend::load_model_config("tiny"), seed + 100, 2);
  for (ir::Inputs& in : inputs) in = ir::select_inputs(graph, std::move(in));
  return inputs;
}

namespace {

ir::RunResult run_f64(const ir::Graph& graph, const ir::Inputs& inputs) {
  ir::RunOptions options;
  options.precision = ir::Precision::f64;
  options.keep_all = true;
  return ir::run(graph, inputs, options);
}

// A neuron value's events per element: a spike is 1, a count n * unit is n.
std::vector<std::vector<double>> events_of(const ir::Value& value, const ir::Trace& trace) {
  std::vector<std::vector<double>> out = trace.steps;
  const double unit = value.domain == ir::Domain::count ? value.unit : 1.0;
  for (auto& step : out)
    for (double& x : step) x /= unit;
  return out;
}

}  // namespace

Comparison expect_same_behaviour(const ir::Graph& before, const ir::Graph& after,
                                 const std::vector<ir::Inputs>& inputs,
                                 const std::vector<std::pair<std::string, std::string>>& merged) {
  EXPECT_TRUE(ir::verify_all(after).empty()) << ir::verify_all(after).front();
  const std::map<std::string, std::string> survivor(merged.begin(), merged.end());
  Comparison result;
  for (size_t o = 0; o < inputs.size(); ++o) {
    const ir::RunResult a = run_f64(before, inputs[o]);
    const ir::RunResult b = run_f64(after, inputs[o]);
    for (const ir::Node& node : before.nodes) {
      if (node.op != ir::Op::lif && node.op != ir::Op::multispike) continue;
      const ir::Value& old_value = before.value(node.outputs[0]);
      auto s = survivor.find(old_value.name);
      const std::string name = s == survivor.end() ? old_value.name : s->second;
      const ir::ValueId id = after.find_value(name);
      if (id < 0) {
        if (o == 0) result.neuron_layers_missing.push_back(old_value.name);
        continue;
      }
      if (o == 0) ++result.neuron_layers_compared;
      EXPECT_EQ(events_of(old_value, a.values.at(old_value.name)),
                events_of(after.value(id), b.values.at(name)))
          << "neuron layer '" << old_value.name << "' differs on observation " << o;
    }
    for (ir::ValueId out : before.outputs) {
      const std::string& name = before.value(out).name;
      const auto& x = a.values.at(name).steps;
      const auto& y = b.values.at(name).steps;
      EXPECT_EQ(x.size(), y.size()) << name;
      for (size_t t = 0; t < x.size() && t < y.size(); ++t) {
        EXPECT_EQ(x[t].size(), y[t].size()) << name;
        for (size_t i = 0; i < x[t].size() && i < y[t].size(); ++i)
          EXPECT_LE(std::abs(x[t][i] - y[t][i]), 1e-9 * std::max(1.0, std::abs(x[t][i])))
              << "output '" << name << "' step " << t << " element " << i;
      }
    }
  }
  return result;
}

int count_ops(const ir::Graph& graph, ir::Op op) {
  int n = 0;
  for (const ir::Node& node : graph.nodes) n += node.op == op;
  return n;
}

}  // namespace pass_testing
