// The detector-noise study behind `nbv detector-noise`: the AprilTag centre columns detected on
// rendered (or recorded) frames against the columns of the projected truth, summarized per eye
// (bias, sd, frame-to-frame correlation) and fitted to the model of stereo/detector_noise.hpp.
// Also the noise file (OpenCV FileStorage YAML, read with io/yaml_reader) that holds the fitted
// model.
//
// Noise file (written by saveDetectorNoise, read by loadDetectorNoise):
//   %YAML:1.0
//   sigma_bias_px: s_b                     the drifting error shared by both eyes, px
//   phi_bias: phi_b                        its AR(1) coefficient per step (1: a constant bias)
//   step_image_px: v                       the clock: the tags' image change per step, px
//                                          (optional; 0 or absent: one step per frame)
//   clock_half_size_m: h                   the tag half size of the clock's scale term (optional)
//   left: { mean_px: mu_L, sigma_ar_px: s_c,L, phi: phi_L, sigma_white_px: s_w,L }
//   right: { ... the same for the right eye }
//   report: { ... }                         optional: what the study measured (ignored on load)
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_tracker.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/scene/scene.hpp"
#include "nbv/stereo/detector_noise.hpp"

namespace nbv {

/// How the study's moving paths move. Planned: as `nbv run` moves with its defaults (the
/// supremum next-best-view planner on a cells fusion of the path's own detections), so the
/// constants describe the detector's error along a run's paths, where the camera often heads for
/// the tags and their images barely move. Walk: a random walk at the run's step that keeps looking
/// at the tags' centroid.
enum class NoisePaths { Planned, Walk };

struct DetectorNoiseStudyOptions {
  int frames = 1500;  ///< frames per slowly moving path (>= 3), as many as a run's steps
  NoisePaths path_kind = NoisePaths::Planned;
  int paths = 4;           ///< slowly moving paths (>= 1); the first starts at the scene start
  int random_poses = 200;  ///< independent random poses (>= 0)
  double step_m = 1e-4;    ///< travel per frame along a path (the run's 0.1 mm)
  /// Random poses and path starts: within this of the start (a run travels 0.15 m).
  double start_spread_m = 0.15;
  double heading_spread_rad = 0.1;  ///< ... looking at the tags' centroid within this angle
  double margin_px = 20.0;  ///< every tag at least this far inside both images, else redrawn
  /// A residual beyond this (either eye) is an outlier (a wrong detection, not noise): counted,
  /// left out of the statistics.
  double outlier_px = 1.0;
  std::uint64_t seed = 1;
  DetectorOptions detector;
  TrackerOptions tracker;  ///< paths detect in windows as `nbv run` does
  bool isValid(std::string* why) const;
};

/// One tag's series of a study: the rig, the tag's true position, the rig's pose at each frame
/// and the residuals (detected minus projected truth) there.
struct CoverageTrack {
  StereoRig rig;
  Vec2 truth = Vec2::Zero();
  std::vector<Pose2> poses;
  ResidualSeries residuals;
};

/// The result of calibrateCoverage (N7).
struct CoverageCalibration {
  double factor = 1.0;  ///< k: the fitted sds are multiplied by this (>= 1)
  double nees_q95 = std::numeric_limits<double>::quiet_NaN();  ///< before scaling
  int samples = 0;                                             ///< NEES values it rests on
};

/// (N7) The coverage of the fitted model. The fit (N4)-(N5) matches the residuals' variance pooled
/// over all tags, but the detector's error is not alike for every tag: on renders its size varies
/// by a factor of ten with the tag's image scale (0.003-0.03 px at 1.2-1.8 m), so a model at the
/// pooled variance is too wide for some tags and too narrow for others, and the narrow ones fall
/// outside their 95% ellipses more often than 5% of the time. calibrateCoverage replays each
/// track through the subpixel fusion with `model` (u = pi(truth) + residual) and takes the NEES
/// e^T P^-1 e of the fused position at the checkpoints (frames counted from the track's start).
/// With q the 95% quantile of those NEES and 5.991 the chi-square(2) 95% bound,
///   k = max(1, sqrt(q / 5.991))                                                          (N7)
/// and every sd of the model (s_b, s_c,e, s_w,e) is multiplied by k: the 95% ellipses then hold
/// the truth in at least 95% of the study's checkpoints. k stays 1 with fewer than 20 NEES.
CoverageCalibration calibrateCoverage(const std::vector<CoverageTrack>& tracks,
                                      const DetectorNoise& model,
                                      const std::vector<int>& checkpoints = {50, 100, 250, 500,
                                                                             1000, 1500});
/// The model with s_b, s_c,e and s_w,e multiplied by `factor` (means and coefficients kept).
DetectorNoise scaledNoise(const DetectorNoise& model, double factor);

/// Residual statistics of one set of frames and the model fitted to the moving paths.
struct DetectorNoiseReport {
  std::string source;    ///< the scene or sequence
  int frames = 0;        ///< stereo frames used
  int detections = 0;    ///< tag observations in both eyes
  int missed = 0;        ///< tags in view not measured (not detected or rejected)
  int occluded = 0;      ///< tags in view left out: a nearer tag may hide them
  int outliers = 0;      ///< residuals beyond outlier_px, left out
  ResidualStats random;  ///< random poses (each observation its own series)
  ResidualStats moving;  ///< slowly moving poses (one series per tag and path)
  /// Fitted to the moving series (and random samples for mu), its sds scaled by coverage.factor.
  DetectorNoise model;
  CoverageCalibration coverage;  ///< (N7) on the moving series
  /// The rig poses of each moving path (a sequence: each run of consecutive frames), frame by
  /// frame; the tags' mean image change per frame along them is the model's step_image_px.
  std::vector<std::vector<Pose2>> paths;
};

struct NoiseStudyProgress {
  int done = 0, total = 0;
};

/// Renders `scene` from random and from slowly moving poses, detects, and fits the noise model.
/// std::nullopt with *why when the options or scene are unusable, rendering fails, or too little
/// was detected to fit. A set *stop ends early (what was measured is still fitted).
std::optional<DetectorNoiseReport> studyDetectorNoise(
    const Scene& scene, const DetectorNoiseStudyOptions& options,
    const std::function<void(const NoiseStudyProgress&)>& progress, const std::atomic<bool>* stop,
    std::string* why);

/// The same over several scenes, pooled into one fit (every scene's series and random poses;
/// the clock over all their paths). Scene i draws its poses from options.seed + i.
std::optional<DetectorNoiseReport> studyDetectorNoise(
    const std::vector<Scene>& scenes, const DetectorNoiseStudyOptions& options,
    const std::function<void(const NoiseStudyProgress&)>& progress, const std::atomic<bool>* stop,
    std::string* why);

/// The same on a recorded sequence (layouts of io/sequence.hpp, rectified first when the rig file
/// holds the full model), which must have poses.csv and targets.csv. Series follow consecutive
/// frame numbers; there are no random poses.
std::optional<DetectorNoiseReport> studySequenceNoise(
    const std::string& sequence_dir, const std::string& rig_path, const DetectorOptions& detector,
    double outlier_px, const std::function<void(const NoiseStudyProgress&)>& progress,
    const std::atomic<bool>* stop, std::string* why);

/// Writes the model with the report of its measurement under `report` (none when null); the
/// file is io/detector_noise_file.hpp's. False with *why naming the file.
bool saveDetectorNoise(const std::string& path, const DetectorNoise& model,
                       const DetectorNoiseReport* report, std::string* why);

}  // namespace nbv
