// `neurotile compile CKPT [--model M] --emit=ir -o FILE.ir [--dump-ir=PASS --dump-path FILE]
//  [--json PATH]`: the float pass pipeline, training form -> inference form; prints what each
// pass changed and writes the final graph in the printer's text form.
#include <iostream>
#include <optional>

#include <fmt/core.h>

#include "compiler/frontend/load_model.h"
#include "compiler/passes/pipeline.h"
#include "ir/error.h"
#include "ir/printer.h"
#include "runtime/atomic_file.h"
#include "tools/command.h"
#include "tools/report.h"

namespace tools {
namespace {

struct CompileArgs {
  std::string checkpoint;
  std::string model;
  std::string emit = "ir";
  std::string output;
  std::string dump_ir;
  std::string dump_path;
  std::string json;
  bool strict = false;
};

void run_compile(const CompileArgs& a) {
  if (a.emit != "ir")
    throw ir::Error("--emit=" + a.emit +
                    " is not available: this build emits the inference-form IR (--emit=ir)");
  if (a.output.empty()) throw ir::Error("compile needs -o FILE.ir for the emitted graph");
  frontend::LoadedModel m = frontend::load_model(
      a.checkpoint, a.model.empty() ? std::nullopt : std::optional(a.model), a.strict, std::cerr);
  passes::PipelineOptions options;
  options.dump_after = a.dump_ir;
  options.dump_path = a.dump_path.empty() && !a.dump_ir.empty() ? a.output + "." + a.dump_ir
                                                                : a.dump_path;
  std::vector<passes::PassReport> reports;
  const ir::Graph folded = passes::run_pipeline(std::move(m.graph), options, &reports);
  runtime::write_file_atomically(a.output, ir::print(folded));

  Table table({"pass", "ops before", "ops after", "params before", "params after",
               "MACs before", "MACs after"});
  nlohmann::json passes_json = nlohmann::json::array();
  for (const passes::PassReport& r : reports) {
    table.add({r.name, std::to_string(r.ops_before), std::to_string(r.ops_after),
               si(r.params_before), si(r.params_after), si(r.macs_before), si(r.macs_after)});
    passes_json.push_back({{"name", r.name}, {"ops_before", r.ops_before},
                           {"ops_after", r.ops_after}, {"params_before", r.params_before},
                           {"params_after", r.params_after}, {"macs_before", r.macs_before},
                           {"macs_after", r.macs_after}, {"notes", r.notes}});
  }
  fmt::print("model {}: float pass pipeline\n{}", m.config.name, table.str());
  for (const passes::PassReport& r : reports)
    for (const std::string& note : r.notes) fmt::print("  {}: {}\n", r.name, note);
  fmt::print("\nwrote the inference-form graph to {}{}\n", a.output,
             options.dump_after.empty() ? "" : " and the graph after " + options.dump_after +
                                                   " to " + options.dump_path);
  write_json(a.json, {{"model", m.config.name}, {"passes", passes_json}});
}

}  // namespace

void add_compile_command(CLI::App& app) {
  auto args = std::make_shared<CompileArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compile", "Run the float pass pipeline (fold BN, gamma, transforms, scales, ...)");
  cmd->add_option("checkpoint", args->checkpoint, "checkpoint (.safetensors)")->required();
  cmd->add_option("--model", args->model, "model config (default: the checkpoint's metadata)");
  cmd->add_option("--emit", args->emit, "what to emit: ir (the inference-form graph as text)");
  cmd->add_option("-o,--output", args->output, "output file");
  cmd->add_option("--dump-ir", args->dump_ir, "also write the graph after this pass");
  cmd->add_option("--dump-path", args->dump_path, "where --dump-ir writes (default OUTPUT.PASS)");
  cmd->add_option("--json", args->json, "also write the facts as JSON to this file");
  cmd->add_flag("--strict", args->strict, "unexpected checkpoint keys are an error");
  cmd->callback([args] { run_compile(*args); });
}

}  // namespace tools
