// The nbv executable's subcommands. Each add*Command registers one CLI11 subcommand whose callback
// runs it and stores its exit code in *exit_code. Only app/ prints and turns errors into codes.
#pragma once

#include <CLI/CLI.hpp>
#include <atomic>
#include <optional>
#include <string>

#include "pipeline/session.hpp"
#include "stereo/stereo_rig.hpp"

namespace nbv::app {

void addSimulateCommand(CLI::App& app, int* exit_code);
void addSceneCommand(CLI::App& app, int* exit_code);
void addRenderCommand(CLI::App& app, int* exit_code);
void addRunCommand(CLI::App& app, int* exit_code);
void addReplayCommand(CLI::App& app, int* exit_code);
void addCalibrateCommand(CLI::App& app, int* exit_code);
void addRenderBoardCommand(CLI::App& app, int* exit_code);
void addDetectorNoiseCommand(CLI::App& app, int* exit_code);

/// Prints "nbv <command>: error: <message>" to stderr and returns code.
int fail(const std::string& command, const std::string& message, int code = 1);
/// A new folder name under out/ (out/<prefix>-YYYYmmdd-HHMMSS), not yet existing.
std::string newOutputDir(const std::string& prefix);
/// Creates dir if needed and checks it can be written; false with *why naming it otherwise.
bool ensureWritableDir(const std::string& dir, std::string* why);

/// The rig of a command: a rig file, or the paper's defaults adjusted by options.
struct RigArgs {
  std::string file;
  int width = 1024, height = 768;
  double fov_deg = 70.0;
  double baseline_m = 0.05;
  void add(CLI::App* sub);
  std::optional<StereoRig> resolve(std::string* why) const;
};

/// Options shared by run and replay: the objective, estimator and detector settings, the outputs.
struct SessionArgs {
  std::string objective = "supremum";
  double step_mm = 0.1, sigma_px = 0.25, rho = 1e-5, decimate = 1.0;
  int threads = 1, dump_every = 0;
  bool full_frame = false;
  std::string out;
  void add(CLI::App* sub);
  /// Fills *s (out_dir: --out or a new folder under out/<command>-...); false with *why naming
  /// the option at fault.
  bool apply(const std::string& command, SessionOptions* s, std::string* why) const;
};

/// While alive, Ctrl-C (SIGINT) sets flag() instead of killing the process, so a long command can
/// stop cleanly with its outputs written.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  const std::atomic<bool>& flag() const;
};

/// The data/ folder shipped with nbv (scenes, default rig): $NBV_DATA, else the source tree's.
std::string dataDir();

}  // namespace nbv::app
