#include <chrono>
#include <csignal>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "io/rig_file.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void nbvOnInterrupt(int) {
  g_interrupted.store(true);
}
}  // namespace

InterruptGuard::InterruptGuard() {
  g_interrupted.store(false);
  std::signal(SIGINT, nbvOnInterrupt);
}
InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, SIG_DFL);
}
const std::atomic<bool>& InterruptGuard::flag() const {
  return g_interrupted;
}

int fail(const std::string& command, const std::string& message, int code) {
  std::cerr << "nbv " << command << ": error: " << message << "\n";
  return code;
}

std::string newOutputDir(const std::string& prefix) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream base;
  base << "out/" << prefix << "-" << std::put_time(&tm, "%Y%m%d-%H%M%S");
  std::string dir = base.str();
  for (int i = 2; fs::exists(dir); ++i) dir = base.str() + "-" + std::to_string(i);
  return dir;
}

bool ensureWritableDir(const std::string& dir, std::string* why) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    *why = dir + ": cannot create the output folder" + (ec ? " (" + ec.message() + ")" : "");
    return false;
  }
  const fs::path probe = fs::path(dir) / ".nbv-write-test";
  { std::ofstream f(probe); }
  if (!fs::exists(probe)) {
    *why = dir + ": the output folder is not writable";
    return false;
  }
  fs::remove(probe, ec);
  return true;
}

void SessionArgs::add(CLI::App* sub) {
  sub->add_option("--objective", objective, "supremum, centroid, circle, straight or oracle")
      ->capture_default_str();
  sub->add_option("--fusion", fusion,
                  "Fusion driving the planner and observations.csv's estimates: cells "
                  "(quantization-cell intersection) or kalman (the paper's filter); both are "
                  "computed and reported in summary.json")
      ->capture_default_str();
  sub->add_option("--cell-margin-px", cell_margin_px,
                  "Cells: widen each detected pixel column by this much on both sides [px] (the "
                  "detector's error)")
      ->capture_default_str();
  sub->add_option("--step-mm", step_mm, "Most travel between observations [mm]")
      ->capture_default_str();
  sub->add_option("--sigma-px", sigma_px, "Pixel noise sigma of Q [px]")->capture_default_str();
  rho_option = sub->add_option("--rho", rho,
                               "Field-of-view barrier weight (eq. 13) (default: the --fusion's, "
                               "see the README; the paper's is 1e-5)");
  sub->add_option("--out", out, "Output folder (default: a new folder under out/)");
  sub->add_option("--dump-frames", dump_every,
                  "Write annotated frames every N frames (N = 1 when given without a value)")
      ->expected(0, 1)
      ->default_str("1");
  sub->add_option("--threads", threads, "AprilTag worker threads per eye")->capture_default_str();
  sub->add_flag("--full-frame", full_frame,
                "Detect on the whole image every frame (default: around the previous frame's tags, "
                "with a whole-image detection every 30 frames)");
  sub->add_option("--decimate", decimate, "AprilTag quad decimation (1: full resolution)")
      ->capture_default_str();
}

bool SessionArgs::apply(const std::string& command, SessionOptions* s, std::string* why) const {
  const auto method = parseMethod(objective);
  if (!method) {
    *why = "--objective: unknown '" + objective +
           "' (known: supremum, centroid, circle, straight, oracle)";
    return false;
  }
  s->method = *method;
  const auto f = parseFusion(fusion);
  if (!f) {
    *why = "--fusion: unknown '" + fusion + "' (known: kalman, cells)";
    return false;
  }
  s->fusion = *f;
  s->cells.margin_px = cell_margin_px;
  if (!s->cells.isValid(why)) return false;
  s->noise = PixelNoise{sigma_px, sigma_px};
  s->planner.step_m = step_mm * 1e-3;
  s->planner.baseline_step_m = s->planner.step_m;
  s->planner.flow.rho = rho_option && rho_option->count() > 0 ? rho : defaultRho(*f);
  s->detector.threads = threads;
  s->detector.decimate = decimate;
  s->tracker.enabled = !full_frame;
  s->dump_every = dump_every;
  s->out_dir = out.empty() ? newOutputDir(command) : out;
  return true;
}

void RigArgs::add(CLI::App* sub) {
  sub->add_option("--rig", file, "Rig calibration file (YAML, DESIGN.md format)");
  sub->add_option("--width", width, "Image width [px]")->capture_default_str();
  sub->add_option("--height", height, "Image height [px]")->capture_default_str();
  sub->add_option("--fov-deg", fov_deg, "Horizontal field of view [deg]")->capture_default_str();
  sub->add_option("--baseline-m", baseline_m, "Stereo baseline b [m]")->capture_default_str();
}

std::optional<StereoRig> RigArgs::resolve(std::string* why) const {
  StereoRig rig;
  if (!file.empty()) {
    const auto rf = loadRigFile(file, why);
    if (!rf) return std::nullopt;
    return rf->rig;
  }
  if (!(fov_deg > 0.0 && fov_deg < 179.0)) {
    *why = "--fov-deg must be in (0, 179), got " + std::to_string(fov_deg);
    return std::nullopt;
  }
  rig.image_width = width;
  rig.image_height = height;
  rig.focal_px = 0.5 * width / std::tan(0.5 * fov_deg * kPi / 180.0);
  rig.cx = 0.5 * width;
  rig.cy = 0.5 * height;
  rig.baseline_m = baseline_m;
  if (!rig.isValid(why)) return std::nullopt;
  return rig;
}

}  // namespace nbv::app
