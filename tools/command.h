// Every subcommand of the `neurotile` CLI registers itself through one of these functions.
#pragma once

#include <CLI/CLI.hpp>

namespace tools {

void add_init_checkpoint_command(CLI::App& app);
void add_inspect_command(CLI::App& app);
void add_eval_command(CLI::App& app);
void add_compile_command(CLI::App& app);
void add_simulate_command(CLI::App& app);
void add_compare_command(CLI::App& app);
void add_demo_command(CLI::App& app);
void add_view_command(CLI::App& app);
void add_sensitivity_command(CLI::App& app);
void add_noc_bench_command(CLI::App& app);
void add_sweep_command(CLI::App& app);

}  // namespace tools
