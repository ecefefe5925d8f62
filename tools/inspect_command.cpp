#include "tools/command.h"

namespace tools {

void add_inspect_command(CLI::App& app) { app.add_subcommand("inspect", "(being built)"); }

}  // namespace tools
