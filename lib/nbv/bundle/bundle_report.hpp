// The bundle adjustment's outputs (lib/CONVENTIONS.md, "Outputs of the bundle adjustment"):
// bundle.json, bundle_estimates.csv, bundle_trajectory.csv, and its figures for summary.json,
// with the errors and NEES against the truth when it is known.
#pragma once

#include <map>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "nbv/bundle/bundle_adjustment.hpp"

namespace nbv {

/// The errors of a result against the truth (tags: id -> true centre; poses: the frames' truth).
struct BundleEvaluation {
  int tags_with_truth = 0;
  double mean_error_m = 0, mean_nees = 0, inside_95 = 0;  ///< inside: NEES < 5.991 (2 dof)
  /// True when the estimates were first moved onto the truth by the rigid motion that fits them
  /// best (a sequence without poses: its frame is the first keyframe's, not the truth's).
  bool aligned = false;
  double align_rotation_rad = 0;
  Vec2 align_translation = Vec2::Zero();
  int poses_with_truth = 0;
  double mean_position_error_m = 0, mean_heading_error_rad = 0;  ///< the keyframes
  /// The odometry's own error on the same keyframes, when there is odometry.
  double odometry_mean_position_error_m = 0, odometry_mean_heading_error_rad = 0;
};

/// Evaluates `result` against `truth`; `align`: first fit the rigid motion (see above).
BundleEvaluation evaluateBundle(const BundleResult& result, const std::map<int, Vec2>& truth,
                                bool align);

/// summary.json's "bundle": the settings, the rig correction with its sigmas, the drift, the
/// solver's figures and, with truth, the evaluation; per tag its estimate and covariance.
nlohmann::json bundleJson(const BundleResult& result, const BundleOptions& options,
                          const std::map<int, Vec2>& truth,
                          const std::optional<BundleEvaluation>& evaluation);

/// Writes bundle.json (`json`), bundle_estimates.csv and bundle_trajectory.csv into `dir`.
bool writeBundleFiles(const std::string& dir, const BundleResult& result,
                      const std::map<int, Vec2>& truth, const nlohmann::json& json,
                      const std::optional<BundleEvaluation>& evaluation, std::string* why);

}  // namespace nbv
