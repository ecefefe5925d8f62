#include "tests/compiler/passes/fold_testing.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>

#include <gtest/gtest.h>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/model_config.h"
#include "compiler/frontend/vla_builder.h"
#include "ir/verifier.h"

namespace fold_testing {

const frontend::SyntheticCheckpoint& tiny_checkpoint(uint64_t seed) {
  static std::map<uint64_t, std::unique_ptr<frontend::SyntheticCheckpoint>> made;
  auto& slot = made[seed];
  if (!slot)
    slot = std::make_unique<frontend::SyntheticCheckpoint>(frontend::make_synthetic_checkpoint(
        frontend::load_model_config("tiny"), seed, 1, frontend::SieForm::training));
  return *slot;
}

const ir::Graph& tiny_training_graph(uint64_t seed) {
  static std::map<uint64_t, std::unique_ptr<ir::Graph>> built;
  auto& slot = built[seed];
  if (!slot) {
    const frontend::SyntheticCheckpoint& synthetic = tiny_checkpoint(seed);
    const frontend::Checkpoint checkpoint =
        frontend::in_memory_checkpoint("synthetic tiny", synthetic.tensors, synthetic.metadata);
    frontend::CheckpointParams params(checkpoint);
    slot = std::make_unique<ir::Graph>(
        frontend::build_model(frontend::load_model_config("tiny"), params));
    ir::verify(*slot);
  }
  return *slot;
}

std::vector<ir::Inputs> observations(const ir::Graph& graph, uint64_t seed, int64_t count) {
  std::vector<ir::Inputs> inputs =
      frontend::calibration_inputs(frontend::load_model_config("tiny"), seed + 500, count);
  for (ir::Inputs& in : inputs) in = ir::select_inputs(graph, std::move(in));
  return inputs;
}

namespace {

bool is_neuron_output(const ir::Graph& graph, ir::ValueId id) {
  const int32_t p = graph.value(id).producer_node;
  if (p < 0) return false;
  const ir::Op op = graph.nodes[static_cast<size_t>(p)].op;
  return op == ir::Op::lif || op == ir::Op::multispike;
}

}  // namespace

Agreement compare(const ir::Graph& before, const ir::Graph& after,
                  const std::vector<ir::Inputs>& inputs, ir::Precision precision) {
  ir::RunOptions options;
  options.precision = precision;
  options.keep_all = true;
  Agreement result;
  for (size_t o = 0; o < inputs.size(); ++o) {
    const ir::RunResult a = ir::run(before, inputs[o], options);
    const ir::RunResult b = ir::run(after, inputs[o], options);
    for (size_t id = 0; id < before.values.size(); ++id) {
      const ir::Value& value = before.values[id];
      const bool neuron = is_neuron_output(before, static_cast<ir::ValueId>(id));
      const ir::ValueId other = after.find_value(value.name);
      if (other < 0) {
        if (neuron && o == 0) result.missing.push_back(value.name);
        continue;
      }
      if (value.domain == ir::Domain::token) continue;
      const ir::Trace& x = a.values.at(value.name);
      const ir::Trace& y = b.values.at(value.name);
      if (x.steps.size() != y.steps.size() || x.shape != y.shape) {
        ++result.event_mismatches;  // a value changed its meaning: never expected
        continue;
      }
      double diff = 0, scale = 0;
      int64_t mismatches = 0;
      const ir::Value& twin = after.value(other);
      const double unit_a = value.domain == ir::Domain::count ? value.unit : 1.0;
      const double unit_b = twin.domain == ir::Domain::count ? twin.unit : 1.0;
      for (size_t t = 0; t < x.steps.size(); ++t)
        for (size_t i = 0; i < x.steps[t].size(); ++i) {
          const double u = x.steps[t][i], v = y.steps[t][i];
          mismatches += u / unit_a != v / unit_b;
          diff = std::max(diff, std::abs(u - v));
          scale = std::max(scale, std::abs(u));
        }
      if (neuron) {
        if (o == 0) ++result.neuron_layers;
        result.event_mismatches += mismatches;
        continue;
      }
      if (o == 0) ++result.values_compared;
      const double relative = scale > 0 ? diff / scale : diff;
      if (std::find(before.outputs.begin(), before.outputs.end(), static_cast<ir::ValueId>(id)) !=
          before.outputs.end())
        result.outputs_max_relative = std::max(result.outputs_max_relative, relative);
      if (relative > result.max_relative) {
        result.max_relative = relative;
        result.worst = value.name;
      }
    }
  }
  return result;
}

std::string describe(const std::string& what, const Agreement& a) {
  std::ostringstream s;
  s << what << ": " << a.neuron_layers << " neuron layers, " << a.event_mismatches
    << " differing neuron outputs, " << a.missing.size() << " neuron layers missing; "
    << a.values_compared << " real values, max relative difference " << a.max_relative;
  if (!a.worst.empty()) s << " (at '" << a.worst << "')";
  s << ", graph outputs " << a.outputs_max_relative;
  return s.str();
}

void expect_fold_keeps_behaviour(const ir::Graph& before, const ir::Graph& after, uint64_t seed) {
  const std::vector<ir::Inputs> inputs = observations(before, seed, 1);
  for (const ir::Precision precision : {ir::Precision::f64, ir::Precision::f32}) {
    const bool f64 = precision == ir::Precision::f64;
    const Agreement a = compare(before, after, inputs, precision);
    const std::string what = std::string(f64 ? "f64" : "f32") + ", seed " + std::to_string(seed);
    EXPECT_GT(a.neuron_layers, 20) << what;
    EXPECT_TRUE(a.missing.empty()) << what;
    EXPECT_EQ(a.event_mismatches, 0) << describe(what, a);
    EXPECT_LE(a.max_relative, f64 ? 1e-9 : 1e-5) << describe(what, a);
    EXPECT_LE(a.outputs_max_relative, f64 ? 1e-9 : 1e-5) << describe(what, a);
  }
}

int64_t count_ops(const ir::Graph& graph, ir::Op op) {
  return std::count_if(graph.nodes.begin(), graph.nodes.end(),
                       [op](const ir::Node& n) { return n.op == op; });
}

int64_t orthogonals_next_to_linears(const ir::Graph& graph) {
  auto produced_by = [&graph](ir::ValueId v, ir::Op op) {
    const int32_t p = graph.value(v).producer_node;
    return p >= 0 && graph.nodes[static_cast<size_t>(p)].op == op;
  };
  int64_t count = 0;
  for (const ir::Node& n : graph.nodes) {
    if (n.op == ir::Op::orthogonal && produced_by(n.inputs[0], ir::Op::linear)) ++count;
    if (n.op == ir::Op::linear && produced_by(n.inputs[0], ir::Op::orthogonal)) ++count;
  }
  return count;
}

int64_t channel_scales(const ir::Graph& graph) {
  return std::count_if(graph.nodes.begin(), graph.nodes.end(), [](const ir::Node& n) {
    return n.op == ir::Op::scale && n.params.count("scale") != 0;
  });
}

}  // namespace fold_testing
