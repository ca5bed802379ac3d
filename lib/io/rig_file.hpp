// Rig calibration files (DESIGN.md contract): OpenCV FileStorage YAML with image_width,
// image_height, focal_px, cx, cy, baseline_m, optionally the full stereo model and rms_px.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "stereo/stereo_rig.hpp"

namespace nbv {

/// The full (unrectified) stereo model as OpenCV's stereoCalibrate/stereoRectify produce it.
struct StereoModel {
  cv::Mat K1, D1, K2, D2, R, T, R1, R2, P1, P2, Q;
  cv::Size image_size;
  /// True when K1 D1 K2 D2 R T are present (enough to rectify).
  bool canRectify() const {
    return !K1.empty() && !D1.empty() && !K2.empty() && !D2.empty() && !R.empty() && !T.empty();
  }
};

struct RigFile {
  StereoRig rig;                     ///< the rectified model the pipeline uses
  std::optional<StereoModel> model;  ///< present when the file holds K1 D1 K2 D2 R T
  std::optional<double> rms_px;      ///< calibration RMS reprojection error, when known
};

/// Reads a rig file. On failure returns std::nullopt and *why names the file and the problem.
std::optional<RigFile> loadRigFile(const std::string& path, std::string* why);

/// Writes a rig file (YAML). On failure returns false and *why names the file.
bool saveRigFile(const std::string& path, const RigFile& rig, std::string* why);

}  // namespace nbv
