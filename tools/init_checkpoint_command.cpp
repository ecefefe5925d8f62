// `neurotile init-checkpoint --model M --seed S -o FILE.safetensors [--observations N]
//  [--json PATH]`: deterministic synthetic weights, BN statistics calibrated on synthetic
// observations; prints the firing rate of every neuron layer.
#include <chrono>

#include <fmt/core.h>

#include "compiler/frontend/checkpoint.h"
#include "compiler/frontend/synthetic_checkpoint.h"
#include "ir/error.h"
#include "tools/command.h"
#include "tools/report.h"

namespace tools {
namespace {

struct InitArgs {
  std::string model;
  uint64_t seed = 0;
  std::string output;
  int64_t observations = 2;
  std::string sie_form = "fused";
  std::string json;
};

void run_init(const InitArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const frontend::ModelConfig config = frontend::load_model_config(a.model);
  ProgressLine progress;
  if (a.sie_form != "fused" && a.sie_form != "training")
    throw ir::Error("--sie-form must be fused or training, not '" + a.sie_form + "'");
  const frontend::SyntheticCheckpoint ckpt = frontend::make_synthetic_checkpoint(
      config, a.seed, a.observations,
      a.sie_form == "training" ? frontend::SieForm::training : frontend::SieForm::fused,
      [&](const std::string& stage, int64_t done, int64_t total) {
        progress.update(stage, done, total);
      });
  progress.done();
  frontend::write_safetensors(a.output, ckpt.tensors, ckpt.metadata);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  Table table({"neuron layer", "module", "op", "firing rate", "min", "max"});
  nlohmann::json layers = nlohmann::json::array();
  double lowest = 1, highest = 0;
  for (const frontend::LayerFiring& f : ckpt.firing) {
    table.add({f.name, f.module, f.op, percent(f.firing_rate), percent(f.min_rate),
               percent(f.max_rate)});
    layers.push_back({{"name", f.name}, {"module", f.module}, {"op", f.op},
                      {"firing_rate", f.firing_rate}, {"min", f.min_rate}, {"max", f.max_rate}});
    lowest = std::min(lowest, f.firing_rate);
    highest = std::max(highest, f.firing_rate);
  }
  int64_t values = 0;
  for (const auto& [key, t] : ckpt.tensors) values += t.numel();
  fmt::print("{}", table.str());
  fmt::print("\nwrote {} ({} tensors, {} parameters) in {:.1f} s; firing rates {} .. {} over {} "
             "calibration observation(s)\n",
             a.output, ckpt.tensors.size(), si(static_cast<double>(values)), seconds,
             percent(lowest), percent(highest), a.observations);
  write_json(a.json, {{"model", config.name}, {"seed", a.seed}, {"output", a.output},
                      {"tensors", ckpt.tensors.size()}, {"parameters", values},
                      {"seconds", seconds}, {"firing", layers}});
}

}  // namespace

void add_init_checkpoint_command(CLI::App& app) {
  auto args = std::make_shared<InitArgs>();
  CLI::App* cmd = app.add_subcommand(
      "init-checkpoint",
      "Write a deterministic synthetic checkpoint with calibrated BatchNorm statistics");
  cmd->add_option("--model", args->model, "model config name or path")->required();
  cmd->add_option("--seed", args->seed, "random seed");
  cmd->add_option("-o,--output", args->output, "output .safetensors file")->required();
  cmd->add_option("--observations", args->observations,
                  "synthetic observations to calibrate BN statistics on (default 2)");
  cmd->add_option("--sie-form", args->sie_form,
                  "SmoothSpike weights in the fused inference form (default) or the training form "
                  "with raw orthogonal transforms H~ per layer");
  cmd->add_option("--json", args->json, "also write the facts as JSON to this file");
  cmd->callback([args] { run_init(*args); });
}

}  // namespace tools
