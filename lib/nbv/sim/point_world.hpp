// The paper's simulation (Sec. V): point targets seen through a quantizing stereo rig.
#pragma once

#include <cstdint>
#include <vector>

#include "nbv/filter/fusion.hpp"
#include "nbv/sim/split_mix64.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// The seed of trial `trial` of a study seeded with `seed`: independent of how trials are split
/// over threads or slices.
std::uint64_t trialSeed(std::uint64_t seed, int trial);

/// Targets uniform in the disc of `radius` about `centre`, redrawn until every target is in the
/// common field of view from `start` (Sec. V).
std::vector<Vec2> drawTargets(SplitMix64& rng, int n, const Vec2& centre, double radius,
                              const StereoRig& rig, const Pose2& start);

/// Point targets observed through the rig: each target in the common field of view is projected
/// to continuous columns, quantized and triangulated by the shared measureColumns().
struct PointWorld {
  StereoRig rig;
  PixelNoise noise;
  std::vector<Vec2> targets;  ///< ground truth, global frame

  /// Observes from `pose` and fuses into `estimates` (one per target, same order). Returns the
  /// number of targets that were out of view (not updated).
  int observeAndFuse(const Pose2& pose, std::vector<TargetEstimate>* estimates) const;
  /// The same through a fusion (target i has id i); estimates[i] receives its estimate.
  int observeAndFuse(const Pose2& pose, FusionMap* fusion,
                     std::vector<TargetEstimate>* estimates) const;
  /// Mean over targets of |x_hat_i - x_i|.
  double meanError(const std::vector<TargetEstimate>& estimates) const;
};

}  // namespace nbv
