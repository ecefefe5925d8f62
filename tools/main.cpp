// neurotile: compile a Spike-driven VLA checkpoint onto neurocore tiles and simulate it.
#include <cstdio>
#include <exception>

#include <fmt/core.h>

#include "ir/error.h"
#include "tools/build_version.h"
#include "tools/command.h"

int main(int argc, char** argv) {
  CLI::App app{"neurotile: a compiler and event-driven simulator for neuromorphic hardware, "
               "for the Spike-driven Vision-Language-Action model"};
  app.set_version_flag("--version", fmt::format("neurotile {} (commit {})", tools::kVersion,
                                                 tools::kBuildCommit),
                       "print the version and the git commit this build was made from");
  app.require_subcommand(1);
  tools::add_init_checkpoint_command(app);
  tools::add_inspect_command(app);
  tools::add_eval_command(app);
  tools::add_compile_command(app);
  tools::add_simulate_command(app);
  tools::add_compare_command(app);
  tools::add_demo_command(app);
  tools::add_view_command(app);
  tools::add_sensitivity_command(app);
  tools::add_noc_bench_command(app);
  tools::add_sweep_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    fmt::print(stderr, "neurotile: error: {}\n", e.what());
    return 1;
  }
  return 0;
}
