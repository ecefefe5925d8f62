#include "tools/command.h"

namespace tools {

void add_init_checkpoint_command(CLI::App& app) { app.add_subcommand("init-checkpoint", "(being built)"); }

}  // namespace tools
