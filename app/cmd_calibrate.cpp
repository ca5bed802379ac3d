// nbv calibrate: stereo calibration from board pairs -> rig file (lib/CONVENTIONS.md format).
#include <unistd.h>

#include <filesystem>
#include <iostream>

#include "board_args.hpp"
#include "commands.hpp"
#include "nbv/calib/stereo_calibration.hpp"
#include "nbv/io/atomic_file.hpp"
#include "nbv/io/rig_file.hpp"

namespace nbv::app {
namespace {

struct CalibrateArgs {
  std::vector<std::string> left, right;
  BoardArgs board;
  std::string out = "rig.yaml";
  calib::CalibrationOptions options;
  bool quiet = false;
};

int runCalibrate(const CalibrateArgs& a) {
  std::string why;
  const auto spec = a.board.spec(&why);
  if (!spec) return fail("calibrate", why, a.board.file_error ? 1 : 2);
  const calib::BoardSpec& board = *spec;
  if (!a.options.isValid(&why))
    return fail("calibrate",
                nameOptions(why, {{"min_views", "--min-views"},
                                  {"min_common_points", "--min-points"},
                                  {"rectify alpha", "--alpha"}}),
                2);
  auto left = calib::expandImageList(a.left, &why);
  if (!left) {
    std::cerr << "nbv calibrate: error: --left: " << why << "\n";
    return 2;
  }
  auto right = calib::expandImageList(a.right, &why);
  if (!right) {
    std::cerr << "nbv calibrate: error: --right: " << why << "\n";
    return 2;
  }
  // The output before the work: a rig file that cannot be written is found out now, not after
  // the calibration (its folder is created, as run --out's is).
  {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!checkReplaceable(a.out, &why)) return fail("calibrate", "--out " + why, 2);
    const fs::path parent = fs::path(a.out).parent_path();
    if (!parent.empty() && !fs::create_directories(parent, ec) && ec)
      return fail("calibrate",
                  "--out " + a.out + ": cannot create its folder (" + ec.message() + ")");
    if (::access(parent.empty() ? "." : parent.c_str(), W_OK) != 0)
      return fail("calibrate", "--out " + a.out + ": its folder is not writable");
  }
  if (left->size() > calib::kMaxCalibrationPairs)
    return fail("calibrate",
                "--left/--right: " + std::to_string(left->size()) +
                    " pairs given; a calibration takes at most " +
                    std::to_string(calib::kMaxCalibrationPairs) +
                    " (its cost grows with the cube of the views): give a spread subset",
                2);
  auto views = calib::loadStereoPairs(*left, *right, &why);
  if (!views) {
    std::cerr << "nbv calibrate: error: " << why << "\n";
    return 1;
  }
  calib::ProgressFn progress;
  if (!a.quiet) progress = [](const std::string& msg) { std::cerr << "  " << msg << "\n"; };
  InterruptGuard interrupt;
  // On a worker thread: OpenCV's calibrateCamera and stereoCalibrate poll no flag (minutes with
  // many views), so an interrupt inside them ends the command from here, before any file is
  // written (the rig file is written below, from the result).
  auto result = runInterruptibly(
      interrupt.flag(),
      [&] {
        return calib::calibrateStereo(*views, board, a.options, &why, progress, &interrupt.flag());
      },
      "nbv calibrate: interrupted during the calibration; no rig file written");
  if (!result && interrupt.flag()) {
    std::cerr << "nbv calibrate: " << why << "; no rig file written\n";
    return kExitInterrupted;
  }
  if (!result) {
    std::cerr << "nbv calibrate: error: "
              << nameOptions(why, {{calib::kSwapLeftRight, "--left and --right"}}) << "\n";
    return 1;
  }
  std::cerr << calib::formatReport(*result);
  // The plausibility check every reader applies, before the file is written: a board size typed
  // in centimetres (--square 2.5) gives a rig of a 5 m baseline no reader would take.
  if (!(result->rig.rig.baseline_m >= kMinBaselineM)) {
    std::cerr << "nbv calibrate: error: the calibrated baseline is " << result->rig.rig.baseline_m
              << " m, no distance between the cameras: are --left and --right the same images? "
              << "no rig file written\n";
    return 1;
  }
  if (!checkPlausibleRig(result->rig.rig, &why)) {
    std::cerr << "nbv calibrate: error: the calibrated rig is implausible: " << why
              << " (is the board's size in metres? --square, --tag-size or the Kalibr target's "
                 "tagSize); no rig file written\n";
    return 1;
  }
  if (!saveRigFile(a.out, result->rig, &why)) {
    std::cerr << "nbv calibrate: error: " << why << "\n";
    return 1;
  }
  std::cerr << "wrote " << a.out << "\n";
  return 0;
}

}  // namespace

void addCalibrateCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<CalibrateArgs>();
  auto* sub = app.add_subcommand(
      "calibrate",
      "Stereo calibration from board image pairs (OpenCV calib3d); writes the rig file");
  sub->add_option("--left", args->left, "left images: glob patterns (quote them) or files")
      ->required()
      ->expected(1, -1);
  sub->add_option("--right", args->right, "right images, matched with --left in order")
      ->required()
      ->expected(1, -1);
  args->board.add(sub);
  sub->add_option("--out", args->out, "rig file to write")
      ->capture_default_str()
      ->check(kNonEmptyPath);
  sub->add_option("--min-views", args->options.min_views, "usable pairs required")
      ->capture_default_str()
      ->check(inIntRange(2, kMaxCount));
  sub->add_option("--min-points", args->options.min_common_points,
                  "board points seen in both images for a pair to count")
      ->capture_default_str()
      ->check(inIntRange(4, kMaxCount));
  sub->add_option("--outlier-factor", args->options.outlier_factor,
                  "reject views with RMS above this times the median (0: keep all)")
      ->capture_default_str()
      ->check(inRange(0.0, 1000.0));
  sub->add_option("--alpha", args->options.rectify_alpha,
                  "stereoRectify alpha: -1 default, 0 valid pixels only, 1 all pixels (-1 or "
                  "[0, 1])")
      ->capture_default_str()
      ->check(inRange(-1.0, 1.0));
  sub->add_flag("--zero-tangent", args->options.zero_tangent, "fix tangential distortion at 0");
  sub->add_flag("--quiet", args->quiet, "no per-pair progress lines");
  sub->callback([args, exit_code] { *exit_code = runCalibrate(*args); });
}

}  // namespace nbv::app
