// Groups of options that several commands share (the rig, the planner's modes, the tags, the
// session of run and replay, --video), each adding its options to a command and applying them to
// the library's options.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <optional>
#include <string>

#include "nbv/pipeline/session.hpp"
#include "nbv/stereo/stereo_rig.hpp"
#include "nbv/viz/video.hpp"

namespace nbv::app {

/// The built-in detector noise model for these images, and its name in summary.json: the fitted
/// edges' model (DetectorNoise{}) was measured on renders; recorded images and the library's own
/// edges (--no-fit-edges) get DetectorNoise::libraryEdges().
DetectorNoise builtInNoise(bool rendered, bool fit_edges, std::string* source = nullptr);

/// Help of --no-fit-edges (detect, detector-noise, run, replay, study).
constexpr const char* kNoFitEdgesHelp =
    "Keep the AprilTag library's own tag edges: skip nbv's sub-pixel edge fit (the subpixel "
    "fusion then uses the built-in noise model measured without it)";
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
  /// Set by apply() when what failed is a file (--noise): exit class 1, not a usage error.
  mutable bool file_error = false;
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

}  // namespace nbv::app
