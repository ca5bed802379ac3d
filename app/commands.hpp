// The nbv executable's subcommands. Each add*Command registers one CLI11 subcommand whose callback
// runs it and stores its exit code in *exit_code. Only app/ prints and turns errors into codes.
#pragma once

#include <CLI/CLI.hpp>
#include <string>

namespace nbv::app {

void addSimulateCommand(CLI::App& app, int* exit_code);
void addSceneCommand(CLI::App& app, int* exit_code);
void addRenderCommand(CLI::App& app, int* exit_code);
void addRunCommand(CLI::App& app, int* exit_code);
void addReplayCommand(CLI::App& app, int* exit_code);
void addCalibrateCommand(CLI::App& app, int* exit_code);
void addRenderBoardCommand(CLI::App& app, int* exit_code);

/// The data/ folder shipped with nbv (scenes, default rig): $NBV_DATA, else the source tree's.
std::string dataDir();

}  // namespace nbv::app
