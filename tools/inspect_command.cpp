// `neurotile inspect (CKPT | --model M | FILE.ntb | NET.nir [--dt S] [--timesteps T]) [--json PATH]`:
// parameters and dense MACs per module beside the paper's figures; for a binary, what it holds
// and its resources and placement; for a NIR graph, its layers (tools/nir_inspect.h).
// `inspect CKPT --keys`: the checkpoint's keys against the model's (tools/key_report.h).
#include <iostream>
#include <optional>

#include <fmt/core.h>

#include "compiler/frontend/load_model.h"
#include "compiler/frontend/synthetic_weights.h"
#include "compiler/frontend/vla_builder.h"
#include "ir/error.h"
#include "runtime/program.h"
#include "sim/neurobench_program.h"
#include "tools/command.h"
#include "tools/key_report.h"
#include "tools/lowering.h"
#include "tools/mapping_report.h"
#include "tools/model_summary.h"
#include "tools/nir_inspect.h"
#include "tools/neurobench_report.h"
#include "tools/paper_figures.h"
#include "tools/report.h"

namespace tools {
namespace {

struct InspectArgs {
  std::string checkpoint;
  std::string model;
  std::string json;
  bool strict = false;
  bool keys = false;  // --keys
  // --dt, --timesteps, --input-domain of a NIR file; --state-dict-key, --allow-global, --rename
  // of a checkpoint
  LoweringArgs lowering;
};

// Parameters of SmoothSpike's per-layer transforms H2 [h, h] and H3 [B, mlp/B, mlp/B].
double training_form_extra(const frontend::ModelConfig& c) {
  if (!c.sie) return 0;
  const double h = static_cast<double>(c.sie->hidden);
  const double block = static_cast<double>(c.sie->mlp / c.sie->h3_blocks);
  return static_cast<double>(c.sie->layers) *
         (h * h + static_cast<double>(c.sie->h3_blocks) * block * block);
}

// A compiled binary: what it holds and the same utilisation tables `compile` prints.
void inspect_binary(const InspectArgs& a) {
  const runtime::Program program = runtime::load_program(a.checkpoint);
  const ir::Graph& g = program.graph;
  int64_t weight_bytes = 0;
  for (const auto& [key, tensor] : g.params) weight_bytes += tensor.numel() * ir::dtype_bytes(tensor.dtype);
  fmt::print("{}: neurotile binary, format version {}, model {} (T = {}), profile '{}'\n"
             "{} nodes, {} values, {} parameter tensors ({} bytes), {} layers, {} slices, {} "
             "routes\n",
             a.checkpoint, program.format_version, g.model, g.timesteps, program.profile.name,
             g.nodes.size(), g.values.size(), g.params.size(), weight_bytes,
             program.map.layers.size(), program.map.slices.size(),
             program.map.routes.routes.size());
  const ir::neurobench::Metrics neurobench = sim::program_static_metrics(program);
  fmt::print("NeuroBench static metrics (docs/neurobench.md):\n{}",
             neurobench_table(neurobench, std::nullopt));
  nlohmann::json facts = report_mapping(program.map, program.profile);
  facts["neurobench"] = neurobench_json(neurobench, std::nullopt);
  facts["binary"] = {{"format_version", program.format_version}, {"model", g.model},
                     {"profile", program.profile.name}, {"nodes", g.nodes.size()},
                     {"parameter_bytes", weight_bytes}};
  write_json(a.json, facts);
}

void run_inspect(const InspectArgs& a) {
  const std::optional<std::string> model =
      a.model.empty() ? std::nullopt : std::optional(a.model);
  const frontend::CheckpointKeyOptions keys = checkpoint_key_options(a.lowering);
  if (a.keys) {
    if (a.checkpoint.empty() || a.checkpoint.ends_with(".ntb") ||
        frontend::is_nir_file(a.checkpoint))
      throw ir::Error("inspect --keys lists a checkpoint's keys: give it a checkpoint "
                      "(.safetensors, .pt), not " +
                      (a.checkpoint.empty() ? std::string("only --model")
                                            : "'" + a.checkpoint + "'"));
    return inspect_keys(a.checkpoint, model, a.strict, keys, a.json);
  }
  if (a.checkpoint.ends_with(".ntb")) return inspect_binary(a);
  if (!a.checkpoint.empty() && frontend::is_nir_file(a.checkpoint))
    return inspect_nir(frontend::load_model(a.checkpoint, model, a.strict, std::cerr,
                                            nir_options(a.lowering), keys),
                       a.json);
  if (a.checkpoint.empty() && a.model.empty())
    throw ir::Error("inspect needs a checkpoint file or --model NAME");
  frontend::LoadedModel loaded;
  if (!a.checkpoint.empty()) {
    loaded = frontend::load_model(a.checkpoint, model, a.strict, std::cerr, {}, keys);
  } else {
    loaded.config = frontend::load_model_config(a.model);
    // A config alone is counted in the fused inference form: what runs once H~ is folded.
    frontend::SyntheticParams shapes_only(0, false);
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
    const double per_step = sie / static_cast<double>(loaded.config.T);
    fmt::print(
        "  how to read the difference: the paper does not say what it counts. Here every\n"
        "  synaptic product counts once per actual execution (Eq. layer_sops): the SVE runs once\n"
        "  per view because multispike neurons have no membrane ({:.2f} G for {} view(s)); the SIE\n"
        "  runs T = {} times over {} tokens ({:.2f} G, {:.2f} G per step; its embedding product\n"
        "  once); MWSF and SpikeACT T times; attention products are included as dense MACs.\n"
        "  The SVE alone is {:.0f} % of the paper's figure. Parameters: SDT-V3-L {:.1f} M (public:\n"
        "  19.0 M) + SmoothSpike {:.1f} M without its MLM head{}.\n",
        sve / 1e9, loaded.config.sve ? loaded.config.sve->views : 0, loaded.config.T,
        loaded.config.text_tokens, sie / 1e9, per_step / 1e9, 100.0 * sve / 1e9 / paper->gflops,
        (s.by_module.count("sve") ? s.by_module.at("sve").params : 0) / 1e6,
        (s.by_module.count("sie") ? s.by_module.at("sie").params : 0) / 1e6,
        a.checkpoint.empty()
            ? fmt::format(" (fused form; the training form adds {:.1f} M of H2, H3)",
                          training_form_extra(loaded.config) / 1e6)
            : "");
    facts["paper"] = {{"params", paper->params}, {"gflops", paper->gflops}};
  }
  const ir::neurobench::Metrics neurobench = ir::neurobench::static_metrics(
      loaded.graph, ir::neurobench::graph_weights(loaded.graph),
      ir::neurobench::parameter_bytes(loaded.graph));
  fmt::print("\nNeuroBench static metrics (docs/neurobench.md):\n{}",
             neurobench_table(neurobench, std::nullopt));
  facts["neurobench"] = neurobench_json(neurobench, std::nullopt);
  write_json(a.json, facts);
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Parameters and dense MACs per module of a checkpoint or a model config; "
      "resources and placement of a binary (.ntb)");
  cmd->add_option("checkpoint", args->checkpoint,
                  "checkpoint (.safetensors), binary (.ntb) or NIR graph (.nir)");
  cmd->add_option("--model", args->model, "model config name (libero, metaworld, tiny, ...) or path");
  cmd->add_option("--json", args->json, "also write the facts as JSON to this file");
  cmd->add_flag("--strict", args->strict, "unexpected checkpoint keys are an error");
  cmd->add_flag("--keys", args->keys,
                "list the checkpoint's keys: against the model's (with --model or the config in "
                "its metadata), else every tensor and skipped entry");
  add_checkpoint_key_options(cmd, args->lowering);
  add_nir_options(cmd, args->lowering);
  cmd->callback([args] { run_inspect(*args); });
}

}  // namespace tools
