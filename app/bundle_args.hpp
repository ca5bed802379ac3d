// --bundle of run and replay: the joint estimator of tags, rig poses and rig correction
// (nbv::bundleAdjust, lib/doc/bundle.md) run on the corners a session detected, its files written
// into the output folder and its figures into summary.json ("bundle"). A build without Ceres
// keeps the options and refuses --bundle with a message naming the package.
#pragma once

#include <CLI/CLI.hpp>
#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>

#include "nbv/pipeline/session.hpp"
#include "nbv/scene/scene.hpp"
#include "nbv/stereo/shared_errors.hpp"

namespace nbv::app {

/// True when this nbv was built with the bundle adjustment (Ceres found).
bool bundleSupported();

struct BundleArgs {
  bool enabled = false;
  double corner_px = kBundleCornerPx;
  double keyframe_px = kBundleKeyframePx;
  double tag_size_m = 0;  ///< replay: the tags' printed size (0: estimated, one for all)
  /// replay: the first keyframe's pose "x,y,theta" for a sequence without poses (the gauge;
  /// empty: the origin, and the evaluation against targets.csv first aligns the estimates).
  std::string start_pose;
  /// Adds --bundle, --bundle-corner-px, --bundle-keyframe-px (and for replay --tag-size-m).
  void add(CLI::App* sub, bool replay);
  /// 0, or prints why --bundle cannot run (a build without Ceres) and returns 2.
  int check(const std::string& command) const;
};

/// Collects the session's associated corners frame by frame and runs the estimator at the end.
class BundleRun {
 public:
  BundleRun(const std::string& command, const BundleArgs& args, bool quiet);
  ~BundleRun();
  /// The rig the session uses (rectified) and the scene's tags (run) when known.
  void setRig(const StereoRig& rig);
  void setScene(const Scene& scene);
  void setTruth(const std::map<int, Vec2>& truth);
  /// The tags' family and black border (replay: the detector's), for --tag-size-m.
  void setFamily(const std::string& family, int border_bits);
  /// The calibration's uncertainty the session considers (a rig file's calibration_sd or the
  /// world's): the rig correction's prior. Not set: the stated default.
  void setCalibrationUncertainty(const CalibrationUncertainty& sd);
  /// One processed frame: odometry (nullptr: none, a sequence without poses), true pose
  /// (nullptr: unknown).
  void add(int frame, const Pose2* odometry, const Pose2* truth, const FrameReport& report);
  /// Runs the estimator, writes bundle.json, bundle_estimates.csv, bundle_trajectory.csv into
  /// `dir` and sets (*extra)["bundle"]. When there is nothing to estimate (no tag seen in both
  /// eyes), warns on stderr and sets (*extra)["bundle"] = {"error": why}. False with *why when a
  /// file cannot be written.
  bool finish(const std::string& dir, nlohmann::json* extra, std::string* why);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nbv::app
