// `neurotile inspect (CKPT | --model M) [--json PATH]`: parameters and dense MACs per module,
// beside the paper's figures.
#include <iostream>
#include <optional>

#include <fmt/core.h>

#include "compiler/frontend/load_model.h"
#include "compiler/frontend/synthetic_weights.h"
#include "compiler/frontend/vla_builder.h"
#include "ir/error.h"
#include "tools/command.h"
#include "tools/model_summary.h"
#include "tools/report.h"

namespace tools {
namespace {

struct InspectArgs {
  std::string checkpoint;
  std::string model;
  std::string json;
  bool strict = false;
};

// The paper's figures for its two configs (Spike-driven VLA, Sec. Experiments and appendix).
struct PaperFigures {
  double params;
  double gflops;
};
std::optional<PaperFigures> paper_figures(const std::string& model) {
  if (model == "libero") return PaperFigures{0.15e9, 15.68};
  if (model == "metaworld") return PaperFigures{0.15e9, 10.5};
  return std::nullopt;
}

void run_inspect(const InspectArgs& a) {
  if (a.checkpoint.empty() && a.model.empty())
    throw ir::Error("inspect needs a checkpoint file or --model NAME");
  frontend::LoadedModel loaded;
  if (!a.checkpoint.empty()) {
    loaded = frontend::load_model(a.checkpoint,
                                  a.model.empty() ? std::nullopt : std::optional(a.model),
                                  a.strict, std::cerr);
  } else {
    loaded.config = frontend::load_model_config(a.model);
    frontend::SyntheticParams shapes_only(0, true);
    loaded.graph = frontend::build_model(loaded.config, shapes_only);
  }
  const ModelSummary s = summarize(loaded.graph);
  const char* order[] = {"sve", "sie", "projections", "state_enc", "mwsf", "spike_act", "head"};
  Table table({"module", "parameters", "dense MACs / forward"});
  nlohmann::json params_json = nlohmann::json::object(), macs_json = nlohmann::json::object();
  for (const char* name : order) {
    auto it = s.by_module.find(name);
    if (it == s.by_module.end()) continue;
    table.add({name, si(it->second.params), si(it->second.dense_macs)});
    params_json[name] = static_cast<int64_t>(it->second.params);
    macs_json[name] = static_cast<int64_t>(it->second.dense_macs);
  }
  table.add({"total", si(s.total.params), si(s.total.dense_macs)});
  fmt::print("model {} (T = {})\n{}", loaded.config.name, loaded.config.T, table.str());

  nlohmann::json facts{{"model", loaded.config.name},
                       {"params", {{"total", static_cast<int64_t>(s.total.params)},
                                   {"by_module", params_json}}},
                       {"macs", {{"total", static_cast<int64_t>(s.total.dense_macs)},
                                 {"by_module", macs_json}}}};
  if (auto paper = paper_figures(loaded.config.name)) {
    const double sie = s.by_module.count("sie") ? s.by_module.at("sie").dense_macs : 0;
    const double sve = s.by_module.count("sve") ? s.by_module.at("sve").dense_macs : 0;
    fmt::print("\npaper: {:.2f} B parameters, {:.2f} GFLOPs; here: {:.3f} B parameters, {:.2f} "
               "G dense MACs\n",
               paper->params / 1e9, paper->gflops, s.total.params / 1e9,
               s.total.dense_macs / 1e9);
    fmt::print(
        "  why they differ: the paper does not say how it counts. Here every synaptic product\n"
        "  is counted once per actual execution: the SVE runs once per view ({:.2f} G, static:\n"
        "  multispike neurons have no membrane), the SIE runs T = {} times over {} tokens\n"
        "  ({:.2f} G, its embedding product once), MWSF and SpikeACT T times; attention\n"
        "  products (QK^T, scores x V) are included as dense MACs.\n",
        sve / 1e9, loaded.config.T, loaded.config.text_tokens, sie / 1e9);
    facts["paper"] = {{"params", paper->params}, {"gflops", paper->gflops}};
  }
  write_json(a.json, facts);
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Parameters and dense MACs per module of a checkpoint or a model config");
  cmd->add_option("checkpoint", args->checkpoint, "checkpoint (.safetensors)");
  cmd->add_option("--model", args->model, "model config name (libero, metaworld, tiny, ...) or path");
  cmd->add_option("--json", args->json, "also write the facts as JSON to this file");
  cmd->add_flag("--strict", args->strict, "unexpected checkpoint keys are an error");
  cmd->callback([args] { run_inspect(*args); });
}

}  // namespace tools
