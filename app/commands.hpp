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

#include "nbv/pipeline/session.hpp"
#include "nbv/stereo/stereo_rig.hpp"
#include "nbv/viz/video.hpp"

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

/// CLI11 checks shared by the commands. A failed check is a usage error (exit 2) whose message
/// names the option as the user wrote it ("--decimate: must be in [1, 8], got 500"); the range
/// is shown by --help.
/// A path option must not be empty (`--out ''` is refused rather than taken as "not given").
extern const CLI::Validator kNonEmptyPath;
/// A number in [lo, hi] (lo_open: in (lo, hi]); --help shows "in [lo, hi]".
CLI::Validator inRange(double lo, double hi, bool lo_open = false);
/// An integer in [lo, hi], compared exactly (up to the largest std::uint64_t, for seeds); --help
/// shows "in [lo, hi]". Every numeric option has one of these two ranges
/// (tests/app/test_option_ranges.cpp checks it).
CLI::Validator inIntRange(long long lo, unsigned long long hi);
/// The largest std::uint64_t: the range of a seed.
constexpr unsigned long long kMaxSeed = ~0ULL;
/// Upper bounds of counts that have no physical limit but must stay sane: trials, scenes, frames.
constexpr int kMaxCount = 1000000;
/// Largest first trial / first scene of a slice (kMaxCount more still fit in an int).
constexpr int kMaxFirstIndex = 1000000000;
/// Largest --threads of simulate and study (0: all cores).
constexpr int kMaxWorkerThreads = 256;
/// Largest field-of-view barrier weight rho (the paper's is 1e-5, the defaults 1e-6 and 1e-5).
constexpr double kMaxRho = 1.0;
/// Largest tag or board square size and tag spacing, metres.
constexpr double kMaxBoardLengthM = 10.0;
/// Largest --cols / --rows of a calibration board.
constexpr int kMaxBoardSide = 100;
/// Largest --first-id of a board (the largest AprilTag family, tagStandard52h13, has 48714 ids).
constexpr int kMaxTagId = 100000;
/// Largest --targets of nbv scene --random and nbv study.
constexpr int kMaxSceneTargets = 1000;
/// Largest --detector-threads / --threads of the AprilTag worker pool.
constexpr int kMaxDetectorThreads = 64;
/// The built-in detector noise model for these images, and its name in summary.json: the fitted
/// edges' model (DetectorNoise{}) was measured on renders; recorded images and the library's own
/// edges (--no-fit-edges) get DetectorNoise::libraryEdges().
DetectorNoise builtInNoise(bool rendered, bool fit_edges, std::string* source = nullptr);

/// Help of --no-fit-edges (detect, detector-noise, run, replay, study).
constexpr const char* kNoFitEdgesHelp =
    "Keep the AprilTag library's own tag edges: skip nbv's sub-pixel edge fit (the subpixel "
    "fusion then uses the built-in noise model measured without it)";
/// Largest --step-mm of run, replay and simulate (the scene may allow less: see checkStepInScene).
constexpr double kMaxStepMm = 1000.0;

/// Prints "nbv <command>: error: <message>" to stderr and returns code.
int fail(const std::string& command, const std::string& message, int code = 1);
/// The library's messages speak of values ("give the board's square size in metres"); this adds
/// " (option)" after each of the given library phrases found in `why`, naming the app's option
/// that gives that value.
std::string nameOptions(std::string why,
                        const std::vector<std::pair<std::string, std::string>>& phrase_options);
/// nameOptions for readRig's remedies, as given to a command reading a sequence's rig (--rig;
/// the file conversions are nbv rig's options).
std::string nameRigOptions(const std::string& why);
/// The end of a run or replay that localized nothing: a warning on stderr naming the cause (no
/// tag detected, or every detection rejected, with the reasons counted and, for negative
/// disparities, the hint that left and right are swapped; the family and border tried when no
/// tag was detected). True when it warned (the command then
/// exits with kExitNoDetection), false when some tag was localized.
bool warnNothingLocalized(const std::string& command, const std::string& source, int frames,
                          int frames_with_detections, int targets_localized,
                          const std::map<std::string, int>& rejections,
                          const DetectorOptions& detector);
/// True (with *why naming `option`) when an input folder or file is `out` or lies inside it:
/// writing (and --force cleaning) there would destroy the input.
bool outputHoldsInput(const std::string& option, const std::string& out,
                      const std::vector<std::string>& inputs, std::string* why);
/// A new folder name under out/ (out/<prefix>-YYYYmmdd-HHMMSS), not yet existing.
std::string newOutputDir(const std::string& prefix);
/// Creates dir if needed and checks it can be written; false with *why naming it otherwise.
bool ensureWritableDir(const std::string& dir, std::string* why);

/// The files a command writes into its output folder, as paths relative to it with shell
/// wildcards ("frames/[0-9]*.png"): what --force removes, and nothing else.
extern const std::vector<std::string> kSessionOutputs;  ///< run and replay --out
extern const std::vector<std::string> kRecordOutputs;   ///< run --record
extern const std::vector<std::string> kStudyOutputs;    ///< simulate --out
extern const std::vector<std::string> kRenderBoardOutputs;
extern const std::vector<std::string> kRenderOutputs;
/// Prepares the output folder given by `option`: refuses an existing non-empty folder (returns 2,
/// *why naming it) unless force, which first removes the files matching nbv_outputs there (and
/// then-empty folders of them); then creates it and checks it can be written (1 with *why when
/// not). 0 when ready.
int prepareOutputDir(const std::string& option, const std::string& dir, bool force,
                     const std::vector<std::string>& nbv_outputs, std::string* why);

/// The progress line of a long command on stderr: redrawn in place with \r on a terminal, a plain
/// line every few seconds otherwise (logs), nothing with --quiet.
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet, double log_interval_s = 5.0);
  ~ProgressLine();
  /// The latest state (one line, no newline).
  void update(const std::string& line);
  /// A message that stays (a warning), printed on its own line even with --quiet.
  void note(const std::string& line);
  /// Ends the progress: the terminal line is closed; a log gets the last state if not yet printed.
  void finish();

 private:
  bool quiet_, tty_;
  double interval_s_;
  double last_print_s_ = -1e300;
  bool open_ = false;    ///< a terminal line is drawn and not yet closed
  std::string pending_;  ///< the last state, not yet printed
  std::chrono::steady_clock::time_point t0_;
  double now() const;
  void print(const std::string& line);
};

/// The rig of a command: a rig file, or the paper's defaults adjusted by options.
struct RigArgs {
  std::string file;
  int width = 1024, height = 768;
  double fov_deg = 70.0;
  double baseline_m = 0.05;
  void add(CLI::App* sub);
  std::optional<StereoRig> resolve(std::string* why) const;
};

/// --flow and --prediction (run, replay, simulate): how a gradient method values a view and
/// realizes it. The defaults differ by command, each the best measured (lib/doc/controller.md):
/// run and replay the paper's for the subpixel fusion, simulate the fusion's own prediction.
struct PlannerModeArgs {
  std::string flow = "paper";
  std::string prediction = "paper";
  void add(CLI::App* sub);
  /// Sets options->flow_mode and ->prediction; false with *why naming the option otherwise.
  bool apply(PlannerOptions* options, std::string* why) const;
};

/// --family and --border-bits, wherever tags are detected (and drawn): the tags' AprilTag family
/// and the width of their black border.
struct TagArgs {
  std::string family = "tag36h11";
  int border_bits = 1;
  CLI::Option* family_option = nullptr;
  CLI::Option* border_option = nullptr;
  /// `defaults` ends the help text: where the values come from when not given.
  void add(CLI::App* sub, const std::string& defaults = "");
  /// Overwrites *family and *border_bits with the options given (leaves the others) and checks
  /// the pair; false with *why naming the options otherwise.
  bool resolve(std::string* family_out, int* border_bits_out, std::string* why) const;
};

/// Options shared by run and replay: the planning method, estimator and detector settings, the
/// outputs.
struct SessionArgs {
  std::string method = "centroid";  ///< --method (alias --objective): a planning Method
  std::string fusion = "subpixel";
  std::string pixels = "subpixel";
  std::string noise;  ///< --noise FILE: the detector noise model ("" = built-in)
  double cell_margin_px = kDetectedCellMarginPx;
  double step_mm = 0.1, sigma_px = 0.25, rho = 1e-5, decimate = 1.0;
  int detector_threads = 1, dump_every = 0;
  bool full_frame = false, force = false, quiet = false;
  bool no_fit_edges = false;  ///< --no-fit-edges: the AprilTag library's own edges
  std::string out;
  std::string video;  ///< --video FILE.mp4: the annotated frames as a video
  double video_fps = 30.0;
  int video_every = 1;
  CLI::Option* rho_option = nullptr;  ///< given: that rho; otherwise the fusion's default
  PlannerModeArgs modes;
  TagArgs tags;              ///< --family, --border-bits (s->detector)
  std::string tag_defaults;  ///< the end of their help (where the defaults come from)
  void add(CLI::App* sub);
  /// Fills *s (out_dir: --out or a new folder under out/<command>-...); false with *why naming
  /// the option at fault.
  bool apply(const std::string& command, SessionOptions* s, std::string* why) const;
};

/// --video of run and replay: a video of the session's annotated frames.
class VideoOutput {
 public:
  /// Without --video, does nothing. Otherwise checks that the file does not exist (unless
  /// --force; --video-fps and --video-every are checked by their ranges): 2 with *why naming the
  /// option otherwise; creates the file's folder (1 with *why on failure) and hooks the writer
  /// into *s. 0 when ready.
  int attach(const SessionArgs& args, SessionOptions* s, std::string* why);
  /// Finishes the file. False with *why when it could not be written. True without --video.
  bool finish(std::string* why);
  /// "FILE: N frames of WxH at F fps", empty without --video.
  std::string describe() const;

 private:
  std::shared_ptr<viz::VideoWriter> writer_;
};

/// While alive, Ctrl-C (SIGINT) and SIGTERM (what batch schedulers and `kill` send) set flag()
/// instead of killing the process, so a long command can stop cleanly with its outputs written
/// (summary.json with "stopped_early": true) and exit with kExitInterrupted.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  const std::atomic<bool>& flag() const;
};

/// The data folder shipped with nbv (scenes): $NBV_DATA, else ../share/nbv from the executable.
std::string dataDir();

}  // namespace nbv::app
