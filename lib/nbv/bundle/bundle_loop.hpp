// The bundle adjustment of a closed loop on a scene or a sequence (`nbv run --bundle`, `nbv replay
// --bundle`, `nbv study --bundle`): the estimator's options from the scene and the rig, and each
// frame's observations from the session's report. A module of its own (nbv_bundle_loop): it joins
// the estimator (nbv_bundle) to the loop's reports (nbv_pipeline).
#pragma once

#include <optional>
#include <string>

#include "nbv/bundle/bundle_adjustment.hpp"
#include "nbv/pipeline/session.hpp"
#include "nbv/scene/scene.hpp"

namespace nbv {

/// The half side of a tag's black square: the printed size (white ring included) times the black
/// square's share of the bitmap's bits (0 for an unknown family).
double tagBlackHalfSide(const std::string& family, int border_bits, double printed_m);

/// What a loop's bundle adjustment is told beyond the rig and the tags.
struct BundleLoopSettings {
  double corner_px = kBundleCornerPx;                 ///< BundleOptions::corner_sigma_px
  double keyframe_px = kBundleKeyframePx;             ///< BundleOptions::keyframe_px
  int threads = 1;                                    ///< Ceres' threads
  std::optional<CalibrationUncertainty> calibration;  ///< not set: the stated default
};

/// The estimator's options: the (rectified) believed rig, the settings and, with a scene, each
/// tag's size, yaw and height (their centres at the optical centres'); without a scene, with
/// tag_size_m > 0, one printed size for every tag of `family`.
BundleOptions bundleLoopOptions(const StereoRig& rig, const Scene* scene,
                                const BundleLoopSettings& settings,
                                const std::string& family = "tag36h11", int border_bits = 1,
                                double tag_size_m = 0);

/// One processed frame's observations (every associated tag's corners in both eyes), with the
/// odometry and the true pose when known (nullptr: none).
BundleFrame bundleFrameOf(int frame, const Pose2* odometry, const Pose2* truth,
                          const FrameReport& report);

}  // namespace nbv
