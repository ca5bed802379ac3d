#include "commands.hpp"

namespace nbv::app {

// Placeholder until the command is implemented.
void addRunCommand(CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand("run", "(not implemented yet)");
  sub->callback([exit_code] { *exit_code = 2; });
}

}  // namespace nbv::app
