// Stereo association of left and right AprilTag detections by tag id, ending in the one
// measurement path nbv::measureColumns (quantization, eq. 1 triangulation, eq. 7 covariance).
#pragma once

#include <string>
#include <vector>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

enum class RejectReason {
  OneImageOnly,
  NonPositiveDisparity,
  DuplicateId,
  UnknownId,
  LowMargin,
  AtImageBorder,
  OverlapsTag
};

/// snake_case name, used as a key in summary.json: one_image_only, non_positive_disparity,
/// duplicate_id, unknown_id, low_margin, at_image_border, overlaps_tag.
const char* toString(RejectReason reason);

struct TagMeasurement {
  int id = -1;
  TagDetection left, right;
  StereoMeasurement m;  ///< from measureColumns(u_left = left.centre.x, u_right = right.centre.x)
};

struct Rejection {
  int id = -1;
  RejectReason reason = RejectReason::OneImageOnly;
  std::string detail;  ///< human-readable: which image, which values
};

struct StereoFrameResult {
  std::vector<TagMeasurement> measurements;  ///< sorted by id
  std::vector<Rejection> rejections;         ///< sorted by id
};

/// Associates detections by tag id. Each id present in either image yields exactly one
/// measurement or one rejection, checked in this order:
///   duplicate_id     the id occurs more than once in the left or in the right image;
///   unknown_id       known_ids is given (a scene is known) and does not contain the id;
///   one_image_only   the id is seen in one image only;
///   low_margin       a detection's decision margin is below min_decision_margin;
///   at_image_border  the white border of either detection (an eighth of the black square's
///                    side beyond its corners) comes within min_border_px of the image's edge
///                    (rig.image_width x rig.image_height): a tag whose border the edge cuts is
///                    detected with its centre frozen near the edge, an outlier for every fusion;
///   overlaps_tag     another tag's black square, detected in the same image, comes within
///                    min_border_px of either detection's white border, and this tag is not
///                    known to be in front of it (a larger disparity, both tags seen once in
///                    both images): a nearer tag sliding over a farther one pulls the farther
///                    one's fitted edges, and so its centre, while the detector still decodes it
///                    (a rendered scene: 1.4 px in the right image over 100 frames, 4 mm of error
///                    at NEES 250);
///   non_positive_disparity  d = x_L - x_R <= 0 after quantization (never triangulated).
/// Otherwise the measurement is measureColumns(rig, noise, pose, u_L, u_R) with u the detected
/// centre columns: x = quantize(u) - cx, eq. (1), eq. (2), eq. (7).
StereoFrameResult associate(const std::vector<TagDetection>& left,
                            const std::vector<TagDetection>& right, const StereoRig& rig,
                            const PixelNoise& noise, const Pose2& pose,
                            const std::vector<int>* known_ids /*nullptr = any*/,
                            double min_decision_margin, double min_border_px = 0.0);

/// Convenience for a pair of images: detect in both, then associate() with the detector's
/// min_decision_margin.
StereoFrameResult measureStereoPair(const AprilTagDetector& detector, const cv::Mat& left,
                                    const cv::Mat& right, const StereoRig& rig,
                                    const PixelNoise& noise, const Pose2& pose,
                                    const std::vector<int>* known_ids);

}  // namespace nbv
