// The nbv executable's subcommands. Each add*Command registers one CLI11 subcommand whose callback
// runs it and stores its exit code in *exit_code. Only app/ prints and turns errors into codes.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "arg_groups.hpp"
#include "interrupt.hpp"
#include "messages.hpp"
#include "option_checks.hpp"
#include "output_dir.hpp"
#include "progress.hpp"

namespace nbv::app {

/// nbv's whole command line on `app` (its description, --version, one required subcommand of the
/// add*Command below): what the nbv executable parses.
void addCommands(CLI::App& app, int* exit_code);
/// The report of a failed parse of `app` (args: the command line without the program name): one
/// line "nbv <command>: error: <what>" naming the option or word as the user wrote it, then the
/// command's usage, on err. Returns 2, the usage error's exit code.
int reportUsageError(const CLI::ParseError& e, const CLI::App& app,
                     const std::vector<std::string>& args, std::ostream& err);
/// The usage of the command given on the command line, on stderr (after a command's own usage
/// error).
void printCommandUsage(const CLI::App& app);

void addSimulateCommand(CLI::App& app, int* exit_code);
void addSceneCommand(CLI::App& app, int* exit_code);
void addRenderCommand(CLI::App& app, int* exit_code);
void addRunCommand(CLI::App& app, int* exit_code);
void addReplayCommand(CLI::App& app, int* exit_code);
void addCalibrateCommand(CLI::App& app, int* exit_code);
void addRenderBoardCommand(CLI::App& app, int* exit_code);
void addRigCommand(CLI::App& app, int* exit_code);
void addVideoCommand(CLI::App& app, int* exit_code);
void addDetectCommand(CLI::App& app, int* exit_code);
void addBagCommand(CLI::App& app, int* exit_code);

/// Exit code of a command that ran to the end but found nothing (replay: no frame with a tag).
constexpr int kExitNoDetection = 3;
/// Exit code of a command stopped by SIGINT or SIGTERM after writing what it had.
constexpr int kExitInterrupted = 130;
void addDetectorNoiseCommand(CLI::App& app, int* exit_code);
void addStudyCommand(CLI::App& app, int* exit_code);

/// The data folder shipped with nbv (scenes): $NBV_DATA, else ../share/nbv from the executable.
std::string dataDir();

}  // namespace nbv::app
