// Files of `nbv study` (the rendered study): the raw per-frame results of each scene (so that
// slices run on many machines merge into exactly what one run writes), the curves against frames
// and against distance, the per-scene table, the summary and the figures.
#pragma once

#include <string>
#include <vector>

#include "nbv/study/rendered_study.hpp"

namespace nbv {

/// The frame checkpoints of the report (frames 250, 500, 1000, 1500 that a run reaches, and its
/// last frame) and the distance checkpoints (1, 2.5, 5, 10, 15 cm).
std::vector<int> renderedFrameCheckpoints(int steps);
const std::vector<double>& renderedDistanceCheckpoints();

/// Error and consistency statistics over the targets of all scenes at one frame or distance.
/// Quartiles interpolate linearly between the sorted errors (type 7); the NEES statistics are
/// over the targets whose covariance is positive definite.
struct ErrorStats {
  int targets = 0;                              ///< targets with an estimate
  int scenes = 0;                               ///< scenes that contributed
  double mean = 0, median = 0, q1 = 0, q3 = 0;  ///< error [m]; NaN without targets
  double mean_nees = 0;                         ///< NaN without a defined NEES
  double frac_inside = 0;  ///< fraction with NEES <= kNees95 (inside the 95% ellipse)
};

/// Writes every output of a rendered study to `dir` (created if missing):
///   error_vs_frames.csv    method,fusion,frame,targets,mean/median/q1/q3 error, mean NEES,
///                          fraction inside the 95% ellipse, after each frame
///   error_vs_distance.csv  the same on a 1 mm grid of distance traveled (the first frame at or
///                          past each grid point), with the number of scenes that got there
///   per_scene.csv          one row per scene, fusion and method: distance, the baselines' step,
///                          mean error at the checkpoints, final NEES and fraction inside
///   summary.json           the parameters and, per fusion and method, the statistics at the
///                          frame and distance checkpoints and the gradient methods' ratio to the
///                          best baseline (circle or straight, same fusion)
///   fig_error_vs_frames.png, fig_error_vs_distance.png  a panel per fusion: per method the
///                          median (solid) with its quartile band and the mean (dashed), log mm
///   raw/study.json, raw/scenes.csv, raw/runs.csv, raw/frames.csv  what `mergeRenderedStudies`
///                          reads
///   timing.json            wall times (the only file that differs between equal runs)
/// and with study --bundle (parameters "bundle"):
///   bundle.csv             method,fusion,frame checkpoint: the bundle-corrected statistics
///                          beside the fused ones, the mean sigmas of focal length and baseline
///   bundle_per_scene.csv   every run's bundle adjustment at each frame checkpoint
///   summary.json           per fusion and method also "bundle": the statistics at the frame
///                          checkpoints and the gradient methods' ratio to the best baseline
/// `parameters` is RenderedStudyOptions::parameters() with "first_scene" and "scenes" set;
/// `scenes` are in scene order. On failure false, *why naming the file.
bool writeRenderedStudy(const std::string& dir, const nlohmann::json& parameters,
                        const std::vector<RenderedScene>& scenes, double wall_seconds,
                        std::string* why, bool stopped_early = false);

/// The statistics of one fusion and method at every checkpoint, for the app's table on stderr:
/// [checkpoint] in renderedFrameCheckpoints() then renderedDistanceCheckpoints() order.
struct RenderedCurveSummary {
  Method method = Method::Supremum;
  Fusion fusion = Fusion::Kalman;
  std::vector<ErrorStats> at_frames, at_distance;
  std::vector<ErrorStats> bundle_at_frames;  ///< study --bundle: at the frame checkpoints
  double mean_distance_m = 0;
};
std::vector<RenderedCurveSummary> summarizeRenderedStudy(const nlohmann::json& parameters,
                                                         const std::vector<RenderedScene>& scenes);

/// Reads slices (folders written by writeRenderedStudy), checks that they are one study (the same
/// parameters, scene ranges that neither overlap nor leave a gap) and writes what one run of all
/// their scenes writes. On failure false, *why naming the folder or file at fault.
bool mergeRenderedStudies(const std::vector<std::string>& dirs, const std::string& out_dir,
                          std::string* why);

/// The hint of mergeRenderedStudies' message for a folder without raw/study.json.
inline constexpr char kNotARenderedStudyFolder[] = "not the output folder of a rendered study?";

}  // namespace nbv
