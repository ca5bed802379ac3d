// The annotated frame of a session (`--dump-frames`, `--video`): both eyes' images with their
// detections beside a top-down map of the trajectory, the true targets, the estimates of the
// fusion in use (3 sigma), the cells' sets and the next best view, with a caption.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/planning/planner.hpp"
#include "nbv/viz/frame.hpp"
#include "nbv/viz/map.hpp"

namespace nbv {

/// What one annotated frame shows.
struct SessionFrameView {
  int frame = 0;
  Pose2 pose;
  const StereoRig* rig = nullptr;
  const cv::Mat* left = nullptr;
  const cv::Mat* right = nullptr;
  const std::vector<TagDetection>* left_detections = nullptr;
  const std::vector<TagDetection>* right_detections = nullptr;
  const StereoFrameResult* result = nullptr;  ///< accepted and rejected detections
  const PlanResult* plan = nullptr;           ///< nullptr while nothing is planned
  const std::vector<Pose2>* path = nullptr;
  const std::map<int, Vec2>* truth = nullptr;
  const FusionMap* fusion = nullptr;  ///< the fusion in use (ellipses)
  const FusionMap* cells = nullptr;   ///< the sets drawn (nullptr: none)
  double distance_m = 0.0;
};

/// The annotations of one eye's detections: accepted when measured, else the rejection's reason.
std::vector<viz::TagAnnotation> tagAnnotations(const std::vector<TagDetection>& detections,
                                               const StereoFrameResult& result,
                                               const StereoRig& rig);

/// Composes the frame. *bounds: the map's extent, chosen at the first frame drawn and kept.
cv::Mat composeSessionFrame(const SessionFrameView& view, std::optional<viz::Bounds>* bounds);

}  // namespace nbv
