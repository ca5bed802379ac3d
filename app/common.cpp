#include <fnmatch.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "nbv/detect/tag_family.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/pipeline/detector_noise_study.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void nbvOnInterrupt(int) {
  g_interrupted.store(true);
}
// A file-size limit (ulimit -f) must show as a failed write (EFBIG), handled like a full disk,
// not kill the process with SIGXFSZ before it can report which file it could not write.
const bool g_sigxfsz_ignored = [] {
  std::signal(SIGXFSZ, SIG_IGN);
  return true;
}();
}  // namespace

InterruptGuard::InterruptGuard() {
  (void)g_sigxfsz_ignored;
  g_interrupted.store(false);
  std::signal(SIGINT, nbvOnInterrupt);
  std::signal(SIGTERM, nbvOnInterrupt);
}
InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}
const std::atomic<bool>& InterruptGuard::flag() const {
  return g_interrupted;
}

const CLI::Validator kNonEmptyPath(
    [](std::string& value) {
      return value.empty() ? std::string("an empty path (give a file or folder name)")
                           : std::string();
    },
    "PATH");

namespace {
/// A bound as --help shows it: an integer without exponent (1000000, not 1e+06), otherwise the
/// shortest form that reads back as the same double (0.001, 1e-05).
std::string boundText(double v) {
  char buf[32];
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
}  // namespace

CLI::Validator inRange(double lo, double hi, bool lo_open) {
  const std::string text =
      std::string(lo_open ? "(" : "[") + boundText(lo) + ", " + boundText(hi) + "]";
  return CLI::Validator(
      [lo, hi, lo_open, text](std::string& value) {
        double v = 0.0;
        std::istringstream in(value);
        char rest = 0;
        const bool number = static_cast<bool>(in >> v) && !(in >> rest);
        if (number && std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi)
          return std::string();
        return "must be in " + text + ", got " + value;
      },
      "in " + text);
}

CLI::Validator inIntRange(long long lo, unsigned long long hi) {
  const std::string text = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, text](std::string& value) {
        const char* begin = value.data();
        const char* end = begin + value.size();
        // CLI11 then reads it with strtoll base 0: "010" would be 8, so a leading zero is refused.
        const std::size_t first_digit = !value.empty() && value[0] == '-' ? 1 : 0;
        if (value.size() > first_digit + 1 && value[first_digit] == '0')
          return "must be an integer in " + text + " (decimal, no leading zero), got " + value;
        bool ok = false;
        if (!value.empty() && value[0] == '-') {
          long long v = 0;
          const auto r = std::from_chars(begin, end, v);
          ok = r.ec == std::errc() && r.ptr == end && v >= lo;
        } else {
          unsigned long long v = 0;
          const auto r = std::from_chars(begin, end, v);
          ok = r.ec == std::errc() && r.ptr == end && v <= hi &&
               (lo <= 0 || v >= static_cast<unsigned long long>(lo));
        }
        return ok ? std::string() : "must be an integer in " + text + ", got " + value;
      },
      "in " + text);
}

int fail(const std::string& command, const std::string& message, int code) {
  std::cerr << "nbv " << command << ": error: " << message << "\n";
  return code;
}

std::string nameOptions(std::string why,
                        const std::vector<std::pair<std::string, std::string>>& phrase_options) {
  for (const auto& [phrase, option] : phrase_options) {
    const auto at = why.find(phrase);
    if (at != std::string::npos) why.insert(at + phrase.size(), " (" + option + ")");
  }
  return why;
}

std::string nameRigOptions(const std::string& why) {
  return nameOptions(why, {{kRigNeedsSquareSize, "convert the rig with nbv rig --square"},
                           {kRigNeedsUnit, "convert the rig with nbv rig --baseline-units"},
                           {kRigNeedsImageSize, "convert the rig with nbv rig --size WxH"},
                           {kRigNeedsBothFiles, "as --rig A,B"}});
}

bool warnNothingLocalized(const std::string& command, const std::string& source, int frames,
                          int frames_with_detections, int targets_localized,
                          const std::map<std::string, int>& rejections,
                          const DetectorOptions& detector) {
  if (targets_localized > 0) return false;
  if (frames_with_detections == 0) {
    std::cerr << "nbv " << command << ": warning: " << source << ": no tag detected in any of the "
              << frames << " frames (tried " << detector.family << " with a "
              << detector.border_bits << "-bit border"
              << (command == "replay"
                      ? ": wrong --family or --border-bits, images too dark, or not a tag sequence?"
                      : "")
              << ")\n";
    return true;
  }
  std::string reasons;
  std::string top;
  int top_count = 0;
  for (const auto& [reason, count] : rejections) {
    reasons += (reasons.empty() ? "" : ", ") + reason + " " + std::to_string(count);
    if (count > top_count) top = reason, top_count = count;
  }
  std::cerr << "nbv " << command << ": warning: " << source << ": tags were detected in "
            << frames_with_detections << " of " << frames
            << " frames but no tag was localized: every detection was rejected ("
            << (reasons.empty() ? "no stereo pair" : reasons) << ")";
  if (top == "non_positive_disparity")
    std::cerr << "; the disparities are negative: are the left and right images swapped?";
  else if (top == "one_image_only")
    std::cerr << "; no tag was seen by both cameras";
  else if (top == "rejected_by_subpixel_fusion")
    std::cerr << "; the subpixel fusion refused every observation (does the --noise file's "
                 "mean_px fit these cameras?)";
  std::cerr << "\n";
  return true;
}

bool outputHoldsInput(const std::string& option, const std::string& out,
                      const std::vector<std::string>& inputs, std::string* why) {
  std::error_code ec;
  const fs::path o = fs::weakly_canonical(fs::absolute(out, ec), ec);
  for (const std::string& in : inputs) {
    const fs::path i = fs::weakly_canonical(fs::absolute(in, ec), ec);
    // `in` equals `out` or lies inside it: --force would clean the folder the input lives in.
    const auto rel = i.lexically_relative(o);
    if (!rel.empty() && *rel.begin() != "..") {
      *why = option + " " + out + ": is (or holds) the input " + in +
             "; write the output to another folder";
      return true;
    }
  }
  return false;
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
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    *why = dir + ": exists and is not a folder (give a folder for the outputs)";
    return false;
  }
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

const std::vector<std::string> kSessionOutputs{"observations.csv", "trajectory.csv", "summary.json",
                                               "frames/[0-9]*.png"};
const std::vector<std::string> kRecordOutputs{"rig.yaml",   "poses.csv",       "targets.csv",
                                              "noise.yaml", "left/[0-9]*.png", "right/[0-9]*.png"};
const std::vector<std::string> kStudyOutputs{
    "error_vs_distance.csv", "summary.json",      "trajectories.csv",
    "snapshots.csv",         "snapshot_sets.csv", "estimates.csv",
    "fig[0-9]*_*.png",       "trials/*.csv",      "trials/study.json"};
const std::vector<std::string> kRenderBoardOutputs{"left_[0-9]*.png", "right_[0-9]*.png",
                                                   "truth_rig.yaml"};
const std::vector<std::string> kRenderOutputs{"left.png", "right.png"};

int prepareOutputDir(const std::string& option, const std::string& dir, bool force,
                     const std::vector<std::string>& nbv_outputs, std::string* why) {
  std::error_code ec;
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec)) {
    if (!force) {
      *why = option + " " + dir +
             ": the folder exists and is not empty (--force replaces nbv's outputs there)";
      return 2;
    }
    // Only nbv's own file names, never other files; then the folders of them left empty.
    std::vector<fs::path> files, dirs;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
      const std::string rel = it->path().lexically_relative(dir).generic_string();
      if (it->is_directory(ec)) {
        dirs.push_back(it->path());
        continue;
      }
      for (const std::string& pattern : nbv_outputs)
        if (fnmatch(pattern.c_str(), rel.c_str(), FNM_PATHNAME) == 0) {
          files.push_back(it->path());
          break;
        }
    }
    for (const fs::path& f : files)
      if (!fs::remove(f, ec) && ec) {
        *why = f.string() + ": cannot remove (" + ec.message() + ")";
        return 1;
      }
    for (auto d = dirs.rbegin(); d != dirs.rend(); ++d)
      for (const std::string& pattern : nbv_outputs) {
        const std::string rel = d->lexically_relative(dir).generic_string();
        if (pattern.rfind(rel + "/", 0) == 0 && fs::is_empty(*d, ec)) {
          fs::remove(*d, ec);
          break;
        }
      }
  }
  return ensureWritableDir(dir, why) ? 0 : 1;
}

ProgressLine::ProgressLine(bool quiet, double log_interval_s)
    : quiet_(quiet),
      tty_(::isatty(STDERR_FILENO) == 1),
      interval_s_(log_interval_s),
      t0_(std::chrono::steady_clock::now()) {}

ProgressLine::~ProgressLine() {
  finish();
}

double ProgressLine::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void ProgressLine::update(const std::string& line) {
  if (quiet_) return;
  const double t = now();
  // A terminal: redrawn at most ten times a second; a log: one line every interval_s_.
  if (t - last_print_s_ < (tty_ ? 0.1 : interval_s_)) {
    pending_ = line;
    return;
  }
  print(line);
  last_print_s_ = t;
}

void ProgressLine::print(const std::string& line) {
  if (tty_) {
    std::fprintf(stderr, "\r%s\033[K", line.c_str());
    open_ = true;
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
  pending_.clear();
}

void ProgressLine::note(const std::string& line) {
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
  std::fprintf(stderr, "%s\n", line.c_str());
}

void ProgressLine::finish() {
  if (!pending_.empty()) print(pending_);
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
}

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
    const auto rf = loadRigFile(file, why);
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
