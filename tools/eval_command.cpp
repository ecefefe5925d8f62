#include "tools/command.h"

namespace tools {

void add_eval_command(CLI::App& app) { app.add_subcommand("eval", "(being built)"); }

}  // namespace tools
