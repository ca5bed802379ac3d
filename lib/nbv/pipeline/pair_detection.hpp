// `nbv detect`: one stereo pair in, every tag's position and uncertainty in the rig frame out.
// The same path as a session's frame: the images are rectified when the rig holds the full model,
// detected, associated by id and triangulated (associate: eq. 1, 2, 7), then each fusion
// (kalman, cells, subpixel) takes the one observation.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/stereo/detector_noise.hpp"
#include "nbv/stereo/shared_errors.hpp"

namespace nbv {

struct PairDetectionOptions {
  DetectorOptions detector;
  PixelNoise noise;                           ///< Q of eq. (7) for kalman
  double cell_margin_px = 0.35;               ///< the cells' margin (a session's default)
  DetectorNoise detector_noise;               ///< the subpixel fusion's model
  std::optional<std::vector<int>> known_ids;  ///< only these ids (unknown_id otherwise)
  /// The calibration's uncertainty every fusion considers (lib/doc/fusions.md, "Shared errors";
  /// nbv detect: the rig file's calibration_sd, else the stated default). Inactive: none.
  SharedErrors shared;
};

/// One tag seen in both eyes: the measurement and each fusion's estimate after it.
struct PairTag {
  TagMeasurement measurement;  ///< detections, columns, eq. (1) position, eq. (7) covariance
  /// Per fusion: the estimate in the rig frame (x right, z forward; metres). A fusion that could
  /// not use the observation (subpixel: see SubpixelFusion::update) has no entry.
  std::map<Fusion, TargetEstimate> fused;
};

struct PairDetection {
  StereoRig rig;  ///< the rig the columns refer to (rectified when rectified is true)
  bool rectified = false;
  std::string conversion;  ///< how the images were converted to 8-bit grey ("" if not)
  cv::Mat left, right;     ///< the images detected in (rectified when rectified)
  std::vector<TagDetection> detections_left, detections_right;
  StereoFrameResult result;   ///< measurements and rejections (associate)
  std::vector<PairTag> tags;  ///< one per measurement, sorted by id
};

/// The rig frame as a global pose: the camera at the origin looking along +y of the global frame,
/// so that global (x, y) = the rig frame's (x, z).
Pose2 rigFramePose();

/// Detects and fuses one pair of images already read (8-bit grey or convertible by toGray8, both
/// of the rig's raw image size). std::nullopt with *why for images of the wrong size or type, an
/// unusable rig or detector options; a pair without tags is not an error (tags empty).
std::optional<PairDetection> detectStereoPair(const cv::Mat& left, const cv::Mat& right,
                                              const RigFile& rig,
                                              const PairDetectionOptions& options,
                                              std::string* why);

/// Reads an image file for detection: PNG strictly (readPng), JPEG as its luma channel, other
/// formats with cv::imread.
/// std::nullopt with *why naming the file otherwise.
std::optional<cv::Mat> readDetectionImage(const std::string& path, std::string* why);

}  // namespace nbv
