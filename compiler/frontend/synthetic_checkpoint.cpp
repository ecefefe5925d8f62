#include "compiler/frontend/synthetic_checkpoint.h"

#include <algorithm>
#include <memory>
#include <set>

#include "compiler/frontend/rate_calibration.h"
#include "compiler/frontend/synthetic_weights.h"
#include "compiler/frontend/vla_builder.h"
#include "input/default_vocabulary.h"
#include "input/observation.h"
#include "ir/cost.h"
#include "ir/error.h"
#include "ir/kernels/parallel.h"

namespace frontend {
namespace {

// Per-channel mean and biased variance of a trace over every position and timestep.
void accumulate_channel_stats(const ir::Trace& x, int64_t axis, std::vector<double>& sum,
                              std::vector<double>& sum_sq, double& count) {
  const ir::Shape& s = x.shape;
  const int64_t rank = static_cast<int64_t>(s.size());
  const int64_t a = axis < 0 ? rank + axis : axis;
  int64_t inner = 1;
  for (int64_t i = a + 1; i < rank; ++i) inner *= s[static_cast<size_t>(i)];
  const int64_t channels = s[static_cast<size_t>(a)];
  for (const std::vector<double>& step : x.steps) {
    const int64_t outer = static_cast<int64_t>(step.size()) / (channels * inner);
    for (int64_t o = 0; o < outer; ++o)
      for (int64_t c = 0; c < channels; ++c)
        for (int64_t i = 0; i < inner; ++i) {
          const double v = step[static_cast<size_t>((o * channels + c) * inner + i)];
          sum[static_cast<size_t>(c)] += v;
          sum_sq[static_cast<size_t>(c)] += v * v;
        }
    count += static_cast<double>(outer * inner);
  }
}

// Runs f(i) for i in [0, count) on every core: one observation per core, each with its own
// interpreter, whose kernels then run on that observation's thread (the same numbers as on
// any number of threads: ir/kernels/parallel.h).
template <class F>
void for_each_observation(size_t count, const F& f) {
  ir::kernels::parallel_tasks(static_cast<int64_t>(count), 1e12, ir::kernels::parallel_workers(),
                              [&](int64_t i, int) { f(static_cast<size_t>(i)); });
}

const ir::Value* input_named(const ir::Graph& graph, const std::string& name) {
  const ir::ValueId id = graph.find_value(name);
  if (id < 0 || std::find(graph.inputs.begin(), graph.inputs.end(), id) == graph.inputs.end())
    return nullptr;
  return &graph.value(id);
}

}  // namespace

input::ObservationSpec observation_spec(const ModelConfig& config) {
  input::ObservationSpec spec;
  spec.views = config.sve ? config.sve->views : 1;
  spec.image_size = config.sve ? config.sve->image_size : 224;
  spec.state_dim = config.state_dim;
  return spec;
}

std::vector<ir::Inputs> calibration_inputs(const ModelConfig& config, uint64_t seed,
                                           int64_t observations) {
  const input::ObservationSpec spec = observation_spec(config);
  const input::WordPiece vocabulary = input::default_vocabulary();
  std::vector<ir::Inputs> inputs;
  for (int64_t o = 0; o < observations; ++o) {
    const input::Observation obs = input::synthetic_observation(
        spec, seed * 1000003ull + 7919ull * static_cast<uint64_t>(o + 1));
    inputs.push_back(input::bind_observation(obs, vocabulary, spec, config.text_tokens));
  }
  return inputs;
}

std::vector<ir::Inputs> calibration_inputs_for(const ir::Graph& graph, uint64_t seed,
                                               int64_t observations) {
  // Only the fields calibration_inputs reads; the rest of the config does not matter here.
  ModelConfig config;
  const ir::Value* image = input_named(graph, "image_main");
  if (image && image->shape.size() == 3) {
    config.sve = SveConfig{};
    config.sve->image_size = image->shape[1];
    config.sve->views = input_named(graph, "image_wrist") ? 2 : 1;
  }
  if (const ir::Value* state = input_named(graph, "state"); state && state->shape.size() == 1)
    config.state_dim = state->shape[0];
  if (const ir::Value* tokens = input_named(graph, "tokens"); tokens && tokens->shape.size() == 1)
    config.text_tokens = tokens->shape[0];
  std::vector<ir::Inputs> inputs = calibration_inputs(config, seed, observations);
  for (ir::Inputs& in : inputs) in = ir::select_inputs(graph, std::move(in));
  return inputs;
}

void calibrate_batchnorm(ir::Graph& graph, const std::vector<ir::Inputs>& inputs,
                         const Progress& progress) {
  std::vector<std::unique_ptr<ir::Interpreter>> runs;
  ir::RunOptions options;
  options.precision = ir::Precision::f32;
  options.keep = values_to_keep(graph);
  for (const ir::Inputs& in : inputs) {
    runs.push_back(std::make_unique<ir::Interpreter>(graph, options));
    runs.back()->bind(in);
  }
  std::vector<ir::Interpreter*> run_ptrs;
  for (const auto& run : runs) run_ptrs.push_back(run.get());
  std::set<std::string> calibrated;  // BN statistics shared by two SVE views: the first sets them
  const auto total = static_cast<int64_t>(graph.nodes.size());
  for (int32_t i = 0; i < static_cast<int32_t>(graph.nodes.size()); ++i) {
    const ir::Node& node = graph.nodes[static_cast<size_t>(i)];
    if (ir::is_neuron(node.op)) calibrate_neuron(graph, i, run_ptrs);
    if (node.op == ir::Op::batchnorm && calibrated.insert(node.params.at("running_mean")).second) {
      const ir::Tensor& mean = graph.param(node.params.at("running_mean"));
      const size_t channels = mean.data.size();
      std::vector<double> sum(channels, 0.0), sum_sq(channels, 0.0);
      double count = 0;
      for (const auto& run : runs)
        accumulate_channel_stats(run->value(node.inputs[0]), node.attrs.get_int("axis"), sum,
                                 sum_sq, count);
      ir::Tensor& m = graph.params.at(node.params.at("running_mean"));
      ir::Tensor& v = graph.params.at(node.params.at("running_var"));
      for (size_t c = 0; c < channels; ++c) {
        const double mu = sum[c] / count;
        const double var = std::max(sum_sq[c] / count - mu * mu, 0.0);
        m.data[c] = static_cast<double>(static_cast<float>(mu));
        // A constant channel (a silent input) keeps unit variance instead of exploding.
        v.data[c] = static_cast<double>(static_cast<float>(var > 1e-8 ? var : 1.0));
      }
    }
    for_each_observation(runs.size(), [&](size_t o) { runs[o]->run_node(i); });
    if (progress && (i % 64 == 0 || i + 1 == total)) progress("calibrating", i + 1, total);
  }
}

std::vector<LayerFiring> measure_firing(const ir::Graph& graph,
                                        const std::vector<ir::Inputs>& inputs) {
  // Only the firing rates are kept of each run.
  std::vector<std::vector<double>> rates(inputs.size());
  for_each_observation(inputs.size(), [&](size_t o) {
    ir::RunResult result = ir::run(graph, inputs[o], ir::RunOptions{});
    for (const ir::NodeStats& stats : result.node_stats) rates[o].push_back(stats.firing_rate);
  });
  std::vector<LayerFiring> firing;
  for (size_t o = 0; o < inputs.size(); ++o) {
    size_t layer = 0;
    for (size_t i = 0; i < graph.nodes.size(); ++i) {
      const ir::Node& node = graph.nodes[i];
      if (node.op != ir::Op::lif && node.op != ir::Op::multispike) continue;
      const double rate = rates[o][i];
      if (o == 0) {
        firing.push_back({graph.value(node.outputs[0]).name, node.module, ir::op_name(node.op),
                          0.0, rate, rate});
      }
      LayerFiring& f = firing[layer++];
      f.firing_rate += rate / static_cast<double>(inputs.size());
      f.min_rate = std::min(f.min_rate, rate);
      f.max_rate = std::max(f.max_rate, rate);
    }
  }
  return firing;
}

SyntheticCheckpoint make_synthetic_checkpoint(const ModelConfig& config, uint64_t seed,
                                              int64_t observations, SieForm sie_form,
                                              const Progress& progress) {
  if (observations < 1) throw ir::Error("calibration needs at least one observation");
  SyntheticParams params(seed, sie_form == SieForm::training);
  ir::Graph graph = build_model(config, params);

  std::vector<ir::Inputs> inputs = calibration_inputs(config, seed, observations);
  for (ir::Inputs& in : inputs) in = ir::select_inputs(graph, std::move(in));
  calibrate_batchnorm(graph, inputs, progress);

  SyntheticCheckpoint out;
  if (progress) progress("measuring firing rates", 0, 1);
  out.firing = measure_firing(graph, inputs);
  // The graph dies here, so its values move into the checkpoint (in checkpoint shapes).
  for (const auto& [key, made] : params.made())
    out.tensors.emplace(key, ir::Tensor{made.shape, made.dtype,
                                        std::move(graph.params.at(key).data)});
  out.metadata["format"] = "neurotile-vla-1";
  out.metadata["config"] = config.json_text;
  out.metadata["seed"] = std::to_string(seed);
  out.metadata["sie_form"] = sie_form == SieForm::training ? "training" : "fused";
  return out;
}

}  // namespace frontend
