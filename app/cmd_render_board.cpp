// nbv render-board: synthetic stereo pairs of a calibration board seen by a known rig, to check
// `nbv calibrate` against the truth.
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "board_args.hpp"
#include "commands.hpp"
#include "nbv/calib/board_render.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/viz/png.hpp"
#include "stream_input.hpp"

namespace nbv::app {
namespace {

struct RenderBoardArgs {
  std::string rig = "defaults";
  BoardArgs board;
  int views = 15;
  unsigned seed = 1;
  std::string out;
  calib::RenderOptions render;
  double max_tilt = 40.0;
  double min_visible = -1.0;  // < 0: whole board for a chessboard, 0.5 for an AprilTag grid
  bool force = false;
};

int runRenderBoard(const RenderBoardArgs& a) {
  std::string why;
  StereoRig rig;
  if (a.rig != "defaults") {
    auto rf = loadRigFileOrStream(a.rig, &why);
    if (!rf) {
      std::cerr << "nbv render-board: error: " << why << "\n";
      return 1;
    }
    rig = rf->rig;
  }
  const auto spec = a.board.spec(&why);
  if (!spec) return fail("render-board", why, a.board.file_error ? 1 : 2);
  const calib::BoardSpec& board = *spec;
  if (!a.render.isValid(&why)) {
    std::cerr << "nbv render-board: error: " << why << "\n";
    return 2;
  }
  // The supersampled canvas (with a margin of up to a quarter side) must stay a sane allocation.
  const double canvas_px =
      1.5 * a.render.supersample * rig.image_width * 1.5 * a.render.supersample * rig.image_height;
  if (canvas_px > 4e8) {
    std::cerr << "nbv render-board: error: a " << rig.image_width << "x" << rig.image_height
              << " rig at --supersample " << a.render.supersample
              << " needs a canvas of more than 400 Mpx; lower --supersample\n";
    return 2;
  }
  OutputFolder folder;  // written into a temporary sibling, moved into place at the end
  if (const int c = folder.open("--out", a.out, a.force, kRenderBoardOutputs, &why))
    return fail("render-board", why, c);
  calib::PoseSamplerOptions sampler;
  sampler.max_tilt_deg = a.max_tilt;
  sampler.min_visible = a.min_visible >= 0.0
                            ? a.min_visible
                            : (board.type == calib::BoardType::Chessboard ? 1.0 : 0.5);
  const auto poses = calib::sampleBoardPoses(rig, board, a.views, a.seed, sampler);
  for (size_t i = 0; i < poses.size(); ++i) {
    for (Eye eye : kEyes) {
      calib::RenderOptions ro = a.render;
      ro.noise_seed = a.seed * 1000u + static_cast<unsigned>(i);
      const cv::Mat img = calib::renderBoardEye(rig, board, poses[i], eye, ro);
      std::ostringstream name;
      name << toString(eye) << "_" << std::setw(2) << std::setfill('0') << i << ".png";
      const std::string path = (std::filesystem::path(folder.path()) / name.str()).string();
      std::string write_why;
      if (!viz::writePng(path, img, &write_why)) {
        std::cerr << "nbv render-board: error: " << folder.named(write_why) << "\n";
        return 1;
      }
    }
  }
  // The truth, for comparison with what `nbv calibrate` recovers.
  RigFile truth;
  truth.rig = rig;
  const std::string truth_path = (std::filesystem::path(a.out) / "truth_rig.yaml").string();
  if (!saveRigFile((std::filesystem::path(folder.path()) / "truth_rig.yaml").string(), truth,
                   &why) ||
      !folder.commit(&why)) {
    std::cerr << "nbv render-board: error: " << folder.named(why) << "\n";
    return 1;
  }
  std::cerr << "wrote " << poses.size() << " stereo pairs of a " << board.describe() << " to "
            << a.out << " (truth: f = " << rig.focal_px << " px, b = " << rig.baseline_m << " m in "
            << truth_path << ")\n";
  return 0;
}

}  // namespace

void addRenderBoardCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<RenderBoardArgs>();
  auto* sub = app.add_subcommand("render-board",
                                 "Render stereo pairs of a calibration board seen by a known rig");
  sub->add_option("--rig", args->rig, "rig file, or 'defaults' for the paper's rig")
      ->capture_default_str();
  args->board.add(sub);
  sub->add_option("--views", args->views, "number of stereo pairs")
      ->capture_default_str()
      ->check(inIntRange(1, 1000));
  sub->add_option("--seed", args->seed, "seed of the board poses")
      ->capture_default_str()
      ->check(inIntRange(0, std::numeric_limits<unsigned>::max()));
  sub->add_option("--out", args->out, "output folder (left_00.png, right_00.png, ...)")
      ->required()
      ->check(kNonEmptyPath);
  sub->add_flag("--force", args->force,
                "Write into an existing non-empty --out, removing nbv's earlier outputs there");
  sub->add_option("--supersample", args->render.supersample, "anti-aliasing factor")
      ->capture_default_str()
      ->check(inIntRange(1, 16));
  sub->add_option("--k1", args->render.k1, "radial lens distortion k1 of both eyes")
      ->capture_default_str()
      ->check(inRange(-0.5, 0.5));
  sub->add_option("--k2", args->render.k2, "radial lens distortion k2 of both eyes")
      ->capture_default_str()
      ->check(inRange(-0.5, 0.5));
  sub->add_option("--noise", args->render.noise_sigma, "Gaussian image noise, gray levels")
      ->capture_default_str()
      ->check(inRange(0.0, 255.0));
  sub->add_option("--max-tilt", args->max_tilt, "largest board tilt, degrees")
      ->capture_default_str()
      ->check(inRange(0.0, 89.0));
  sub->add_option("--min-visible", args->min_visible,
                  "fraction of board points inside both images (default: 1 chessboard, 0.5 "
                  "AprilTag grid)")
      ->check(inRange(0.0, 1.0));
  sub->callback([args, exit_code] { *exit_code = runRenderBoard(*args); });
}

}  // namespace nbv::app
