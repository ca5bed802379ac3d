#include "commands.hpp"

namespace nbv::app {

// Placeholder until the command is implemented.
void addSimulateCommand(CLI::App& app, int* exit_code) {
  auto* sub = app.add_subcommand("simulate", "(not implemented yet)");
  sub->callback([exit_code] { *exit_code = 2; });
}

}  // namespace nbv::app
