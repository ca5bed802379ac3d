#include "arg_groups.hpp"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "messages.hpp"
#include "nbv/detect/tag_family.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"
#include "option_checks.hpp"
#include "output_dir.hpp"
#include "stream_input.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

void PlannerModeArgs::add(CLI::App* sub) {
  sub->add_option("--flow", flow,
                  "How the gradient methods move between observations: constant (the whole step "
                  "along the next best view's direction, facing the targets) or paper (the "
                  "gradient flow of eq. 14)")
      ->capture_default_str();
  sub->add_option("--prediction", prediction,
                  "How the gradient methods value a view: fusion (what the driving fusion would "
                  "leave: cells from the set, subpixel from its filter) or paper (eq. 8 on the "
                  "estimates' mean and covariance); the same for kalman")
      ->capture_default_str();
}

bool PlannerModeArgs::apply(PlannerOptions* o, std::string* why) const {
  const auto f = parseFlowMode(flow);
  if (!f) {
    *why = "--flow: unknown '" + flow + "' (known: constant, paper)";
    return false;
  }
  const auto p = parsePrediction(prediction);
  if (!p) {
    *why = "--prediction: unknown '" + prediction + "' (known: fusion, paper)";
    return false;
  }
  o->flow_mode = *f;
  o->prediction = *p;
  return true;
}

void TagArgs::add(CLI::App* sub, const std::string& defaults) {
  family_option = sub->add_option("--family", family,
                                  "AprilTag family of the tags: " + tagFamilyList() +
                                      (defaults.empty() ? " (default: tag36h11)" : defaults));
  border_option =
      sub->add_option("--border-bits", border_bits,
                      "Width of the tags' black border in bits: 1 as the AprilTag library prints "
                      "its families, "
                      "2 for Kalibr's aprilgrid (tag36h11 with a 2-bit border; classic square "
                      "families only). "
                      "Never 2 on stock 1-bit tags: it finds wrongly sized quads there" +
                          (defaults.empty() ? std::string(" (default: 1)") : defaults))
          ->check(inIntRange(1, kMaxBorderBits));
}

bool TagArgs::resolve(std::string* family_out, int* border_bits_out, std::string* why) const {
  const bool f_given = family_option && family_option->count() > 0;
  const bool b_given = border_option && border_option->count() > 0;
  const std::string f = f_given ? family : *family_out;
  const int b = b_given ? border_bits : *border_bits_out;
  if (!checkTagBorder(f, b, why)) {
    const std::string which = f_given && b_given ? "--family, --border-bits"
                              : f_given          ? "--family"
                              : b_given          ? "--border-bits"
                                                 : "the tags' family and border";
    *why = which + ": " + *why;
    return false;
  }
  *family_out = f;
  *border_bits_out = b;
  return true;
}

void SessionArgs::add(CLI::App* sub) {
  modes.add(sub);
  sub->add_option("--method,--objective", method,
                  "How the camera is driven: supremum or centroid (the next best view of that "
                  "objective), circle or straight (the baselines) or oracle")
      ->capture_default_str();
  sub->add_option("--fusion", fusion,
                  "Fusion driving the planner and observations.csv's estimates: cells "
                  "(quantization-cell intersection), kalman (the paper's filter) or subpixel "
                  "(continuous columns; needs --pixels subpixel); all are computed and reported "
                  "in summary.json")
      ->capture_default_str();
  sub->add_option("--pixels", pixels,
                  "integer: the paper's measurement floor(u) + 0.5 only; subpixel: the "
                  "continuous detected columns also go to the subpixel fusion, run beside kalman "
                  "and cells")
      ->capture_default_str();
  sub->add_option("--noise", noise,
                  "Detector noise file of the subpixel fusion, as written by nbv detector-noise "
                  "(default: the built-in constants; needs --pixels subpixel)");
  sub->add_option("--cell-margin-px", cell_margin_px,
                  "Cells: widen each detected pixel column by this much on both sides [px] (the "
                  "detector's error)")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx));
  sub->add_option("--step-mm", step_mm,
                  "Most travel between observations [mm] (at most the distance from the start to "
                  "the farthest tag)")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxStepMm, true));
  sub->add_option("--sigma-px", sigma_px, "Pixel noise sigma of Q [px]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx, true));
  rho_option = sub->add_option("--rho", rho,
                               "Field-of-view barrier weight (eq. 13) (default: the --fusion's, "
                               "see the README; the paper's is 1e-5)")
                   ->check(inRange(0.0, kMaxRho));
  sub->add_option("--out", out, "Output folder (default: a new folder under out/)")
      ->check(kNonEmptyPath);
  sub->add_option("--dump-frames", dump_every,
                  "Write annotated frames every N frames (N = 1 when given without a value)")
      ->expected(0, 1)
      ->default_str("1")
      ->check(inIntRange(0, kMaxCount));
  sub->add_option("--detector-threads", detector_threads, "AprilTag worker threads per eye")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxDetectorThreads));
  sub->add_flag("--force", force,
                "Write into an existing non-empty --out, removing nbv's earlier outputs there");
  sub->add_flag("--quiet", quiet, "No progress line");
  sub->add_option("--video", video,
                  "Write the annotated frames as a video (MPEG-4; FILE.mp4), besides --dump-frames")
      ->check(kNonEmptyPath);
  sub->add_option("--video-fps", video_fps, "Frame rate of the --video file [frames/s]")
      ->capture_default_str()
      ->check(inRange(0.0, 1000.0, true));
  sub->add_option("--video-every", video_every, "Put every N-th frame into the --video file")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxCount));
  sub->add_flag("--full-frame", full_frame,
                "Detect on the whole image every frame (default: around the previous frame's tags, "
                "with a whole-image detection every 30 frames)");
  sub->add_option("--decimate", decimate,
                  "AprilTag quad decimation (1: full resolution); the image must keep at least " +
                      std::to_string(kMinDetectSide) + " px per side after it")
      ->capture_default_str()
      ->check(inRange(1.0, kMaxDecimate));
  sub->add_flag("--no-fit-edges", no_fit_edges, kNoFitEdgesHelp);
  tags.add(sub, tag_defaults);
}

DetectorNoise builtInNoise(bool rendered, bool fit_edges, std::string* source) {
  if (source)
    *source = !rendered   ? "built-in (recorded images)"
              : fit_edges ? "built-in"
                          : "built-in (library edges)";
  return rendered && fit_edges ? DetectorNoise{} : DetectorNoise::libraryEdges();
}

bool SessionArgs::apply(const std::string& command, SessionOptions* s, std::string* why) const {
  const auto m = parseMethod(method);
  if (!m) {
    *why =
        "--method: unknown '" + method + "' (known: supremum, centroid, circle, straight, oracle)";
    return false;
  }
  s->method = *m;
  const auto f = parseFusion(fusion);
  if (!f) {
    *why = "--fusion: unknown '" + fusion + "' (known: kalman, cells, subpixel)";
    return false;
  }
  s->fusion = *f;
  const auto px = parsePixels(pixels);
  if (!px) {
    *why = "--pixels: unknown '" + pixels + "' (known: integer, subpixel)";
    return false;
  }
  s->pixels = *px;
  if (!checkFusionPixels(*f, *px, why)) {
    *why = "--fusion " + fusion + " with --pixels " + pixels + ": " + *why +
           " (give --pixels subpixel)";
    return false;
  }
  // replay reads recorded images (it takes a recording's own noise.yaml over this: cmd_replay).
  s->detector_noise = builtInNoise(command != "replay", !no_fit_edges, &s->detector_noise_source);
  if (!noise.empty()) {
    if (*px != Pixels::Subpixel) {
      *why = "--noise " + noise + ": used only by the subpixel fusion (give --pixels subpixel)";
      return false;
    }
    const auto model = loadDetectorNoise(noise, why);
    if (!model) {
      file_error = true;
      *why = "--noise " + *why;
      return false;
    }
    s->detector_noise = *model;
    s->detector_noise_source = noise;
  }
  s->cells.margin_px = cell_margin_px;
  if (!s->cells.isValid(why)) {
    *why = nameOptions(*why, {{kCellMargin, "--cell-margin-px"}});
    return false;
  }
  s->noise = PixelNoise{sigma_px, sigma_px};
  s->planner.step_m = step_mm * 1e-3;
  s->planner.baseline_step_m = s->planner.step_m;
  s->planner.flow.rho = rho_option && rho_option->count() > 0 ? rho : defaultRho(*f);
  if (!modes.apply(&s->planner, why)) return false;
  s->detector.threads = detector_threads;
  s->detector.decimate = decimate;
  s->detector.fit_edges = !no_fit_edges;
  if (!tags.resolve(&s->detector.family, &s->detector.border_bits, why)) return false;
  s->tracker.enabled = !full_frame;
  if (!checkDumpEvery(dump_every, why)) {
    *why = "--dump-frames: " + *why;
    return false;
  }
  s->dump_every = dump_every;
  s->out_dir = out.empty() ? newOutputDir(command) : out;
  return true;
}

int VideoOutput::attach(const SessionArgs& args, SessionOptions* s, std::string* why) {
  if (args.video.empty()) return 0;
  std::error_code ec;
  if (fs::exists(args.video, ec) && !args.force) {
    *why = "--video " + args.video + ": the file exists (--force replaces it)";
    return 2;
  }
  const fs::path parent = fs::path(args.video).parent_path();
  if (!parent.empty() && !fs::create_directories(parent, ec) && ec) {
    *why = "--video " + args.video + ": cannot create its folder (" + ec.message() + ")";
    return 1;
  }
  auto w = viz::VideoWriter::create(args.video, args.video_fps, why);
  if (!w) return 1;
  writer_ = std::move(w);
  s->frame_sink = [w = writer_](int, const cv::Mat& image, std::string* sink_why) {
    return w->write(image, sink_why);
  };
  s->frame_sink_every = args.video_every;
  return 0;
}

bool VideoOutput::finish(std::string* why) {
  return !writer_ || writer_->close(why);
}

std::string VideoOutput::describe() const {
  if (!writer_) return "";
  std::ostringstream os;
  os << writer_->path() << ": " << writer_->frames() << " frames of " << writer_->size().width
     << "x" << writer_->size().height << " at " << writer_->fps() << " fps";
  return os.str();
}

void RigArgs::add(CLI::App* sub) {
  sub->add_option("--rig", file,
                  "Rig calibration: a file, a pair A,B or a folder, in any format nbv rig reads");
  sub->add_option("--width", width, "Image width [px]")
      ->capture_default_str()
      ->check(inIntRange(kMinImageSide, kMaxImageSide));
  sub->add_option("--height", height, "Image height [px]")
      ->capture_default_str()
      ->check(inIntRange(kMinImageSide, kMaxImageSide));
  sub->add_option("--fov-deg", fov_deg, "Horizontal field of view [deg]")
      ->capture_default_str()
      ->check(inRange(kMinFovDeg, kMaxFovDeg));
  sub->add_option("--baseline-m", baseline_m, "Stereo baseline b [m]")
      ->capture_default_str()
      ->check(inRange(kMinBaselineM, kMaxBaselineM));
}

std::optional<StereoRig> RigArgs::resolve(std::string* why) const {
  StereoRig rig;
  if (!file.empty()) {
    const auto rf = loadRigFileOrStream(file, why);  // --rig <(...) too
    if (!rf) return std::nullopt;
    return rf->rig;
  }
  rig.image_width = width;
  rig.image_height = height;
  rig.focal_px = 0.5 * width / std::tan(0.5 * fov_deg * kPi / 180.0);
  rig.cx = 0.5 * width;
  rig.cy = 0.5 * height;
  rig.baseline_m = baseline_m;
  if (!checkPlausibleRig(rig, why)) return std::nullopt;
  return rig;
}

}  // namespace nbv::app
