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
/// Also accepts the pair of files OpenCV's stereo_calib sample writes: `path` is its
/// intrinsics.yml (M1 D1 M2 D2) or extrinsics.yml (R T R1 R2 P1 P2 Q), the other being read from
/// the same folder (a name prefix/suffix around "intrinsics"/"extrinsics" is kept), or a folder
/// holding both. See loadStereoCalibFiles.
std::optional<RigFile> loadRigFile(const std::string& path, std::string* why);

/// Reads OpenCV stereo_calib output: intrinsics (M1 D1 M2 D2) and extrinsics (R T R1 R2 P1 P2 Q).
/// Rectified rig: focal_px = P1(0,0), cx = P1(0,2) + 0.5, cy = P1(1,2) + 0.5 (OpenCV puts pixel
/// centres at integers, DESIGN.md at i + 0.5), baseline_m = |P2(0,3) / P2(0,0)| in the units of T
/// (stereo_calib's default square size 1 gives board squares, not metres). The sample stores no
/// image size: image_width/image_height keys are used when either file has them, otherwise the
/// size is taken as (round(2 cx), round(2 cy)) from K1's principal point, an approximation
/// (exact only for a centred principal point).
std::optional<RigFile> loadStereoCalibFiles(const std::string& intrinsics_path,
                                            const std::string& extrinsics_path, std::string* why);

/// Writes a rig file (YAML). On failure returns false and *why names the file.
bool saveRigFile(const std::string& path, const RigFile& rig, std::string* why);

}  // namespace nbv
