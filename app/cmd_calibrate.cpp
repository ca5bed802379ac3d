// nbv calibrate: stereo calibration from board pairs -> rig file (DESIGN.md format).
#include <iostream>

#include "calib/stereo_calibration.hpp"
#include "commands.hpp"
#include "io/rig_file.hpp"

namespace nbv::app {
namespace {

struct CalibrateArgs {
  std::vector<std::string> left, right;
  std::string board = "chessboard";
  int cols = 9, rows = 6;
  double square = 0.025, tag_size = 0.04, tag_spacing = 0.012;
  int first_id = 0;
  std::string out = "rig.yaml";
  calib::CalibrationOptions options;
  bool quiet = false;
};

int runCalibrate(const CalibrateArgs& a) {
  auto type = calib::parseBoardType(a.board);
  if (!type) {
    std::cerr << "nbv calibrate: error: unknown board '" << a.board
              << "' (expected chessboard or apriltag)\n";
    return 2;
  }
  calib::BoardSpec board;
  board.type = *type;
  board.cols = a.cols;
  board.rows = a.rows;
  board.square_m = a.square;
  board.tag_size_m = a.tag_size;
  board.spacing_m = a.tag_spacing;
  board.first_id = a.first_id;
  std::string why;
  if (!board.isValid(&why)) {
    std::cerr << "nbv calibrate: error: board: " << why << "\n";
    return 2;
  }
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
  auto views = calib::loadStereoPairs(*left, *right, &why);
  if (!views) {
    std::cerr << "nbv calibrate: error: " << why << "\n";
    return 1;
  }
  calib::ProgressFn progress;
  if (!a.quiet) progress = [](const std::string& msg) { std::cerr << "  " << msg << "\n"; };
  auto result = calib::calibrateStereo(*views, board, a.options, &why, progress);
  if (!result) {
    std::cerr << "nbv calibrate: error: " << why << "\n";
    return 1;
  }
  std::cerr << calib::formatReport(*result);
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
  sub->add_option("--board", args->board, "board type: chessboard or apriltag (tag36h11 grid)")
      ->capture_default_str();
  sub->add_option("--cols", args->cols, "inner corners (chessboard) or tags per row")
      ->capture_default_str();
  sub->add_option("--rows", args->rows, "inner corners (chessboard) or tags per column")
      ->capture_default_str();
  sub->add_option("--square", args->square, "chessboard square size (its unit is b's), metres")
      ->capture_default_str();
  sub->add_option("--tag-size", args->tag_size, "AprilTag black-square edge, metres")
      ->capture_default_str();
  sub->add_option("--tag-spacing", args->tag_spacing, "gap between neighbouring tags, metres")
      ->capture_default_str();
  sub->add_option("--first-id", args->first_id, "id of the grid's top-left tag")
      ->capture_default_str();
  sub->add_option("--out", args->out, "rig file to write")->capture_default_str();
  sub->add_option("--min-views", args->options.min_views, "usable pairs required")
      ->capture_default_str();
  sub->add_option("--min-points", args->options.min_common_points,
                  "board points seen in both images for a pair to count")
      ->capture_default_str();
  sub->add_option("--outlier-factor", args->options.outlier_factor,
                  "reject views with RMS above this times the median (0: keep all)")
      ->capture_default_str();
  sub->add_option("--alpha", args->options.rectify_alpha,
                  "stereoRectify alpha: -1 default, 0 valid pixels only, 1 all pixels")
      ->capture_default_str();
  sub->add_flag("--zero-tangent", args->options.zero_tangent, "fix tangential distortion at 0");
  sub->add_flag("--quiet", args->quiet, "no per-pair progress lines");
  sub->callback([args, exit_code] { *exit_code = runCalibrate(*args); });
}

}  // namespace nbv::app
