// The paper's simulation (Sec. V): point targets seen through a quantizing stereo rig.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "nbv/filter/fusion.hpp"
#include "nbv/sim/split_mix64.hpp"
#include "nbv/sim/world.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// The seed of trial `trial` of a study seeded with `seed`: independent of how trials are split
/// over threads or slices.
std::uint64_t trialSeed(std::uint64_t seed, int trial);

/// Targets uniform in the disc of `radius` about `centre`, redrawn until every target is in the
/// common field of view from `start` (Sec. V).
std::vector<Vec2> drawTargets(SplitMix64& rng, int n, const Vec2& centre, double radius,
                              const StereoRig& rig, const Pose2& start);

/// The continuous columns of camera-frame point p through the true rig of a world's draw
/// (lib/doc/world.md; the point world's plane is the rig's horizontal plane, row cy): the eyes at
/// x = -+b_t/2, the right eye turned by its yaw (its image moves right by about f_t yaw px), and
/// the residual distortion of each eye about the true principal point, where the image at u shows
/// the ideal image at c + (u - c)(1 + k1 ((u - c) / f_t)^2), inverted by fixed-point steps:
///   u_L = c + D^-1(f_t (x + b_t/2) / z),   u_R = c + D^-1(f_t tan(atan((x - b_t/2) / z) + yaw)),
/// D(a) = a (1 + k1 (a / f_t)^2), c = cx_t. The pitch (vertical disparity) leaves the plane's
/// columns unchanged.
StereoColumns projectThroughTruth(const WorldRealization& world, const Vec2& p);

/// Point targets observed through the rig: each target in the common field of view is projected
/// to continuous columns, quantized and triangulated by the shared measureColumns().
struct PointWorld {
  StereoRig rig;  ///< the rig the estimator believes (and, without `realization`, the one imaging)
  PixelNoise noise;
  std::vector<Vec2> targets;  ///< ground truth, global frame
  /// A world's draw (issue 29): the targets are imaged through its true rig from the true pose,
  /// triangulated through `rig` from the estimator's pose. None: the paper's world.
  std::optional<WorldRealization> realization;

  /// Observes from `pose` and fuses into `estimates` (one per target, same order). Returns the
  /// number of targets that were out of view (not updated).
  int observeAndFuse(const Pose2& pose, std::vector<TargetEstimate>* estimates) const;
  /// The same through a fusion (target i has id i); estimates[i] receives its estimate.
  int observeAndFuse(const Pose2& pose, FusionMap* fusion,
                     std::vector<TargetEstimate>* estimates) const;
  /// The same with the world's errors: imaged from `true_pose`, fused as seen from `pose` (the
  /// odometry's); without a realization and with true_pose == pose, the call above.
  int observeAndFuse(const Pose2& true_pose, const Pose2& pose, FusionMap* fusion,
                     std::vector<TargetEstimate>* estimates) const;
  /// The rig that images the targets: the realization's true rig, or `rig`.
  const StereoRig& imagingRig() const { return realization ? realization->truth : rig; }
  /// Mean over targets of |x_hat_i - x_i|.
  double meanError(const std::vector<TargetEstimate>& estimates) const;
};

}  // namespace nbv
