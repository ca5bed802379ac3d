// Unrectified test data: a plausible distorted stereo model around a rectified rig, and the
// inverse of Rectifier::rectify that turns rectified (e.g. rendered) images into what that
// model's cameras would have recorded.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "nbv/io/rectify.hpp"

namespace nbv::test {

/// A plausible unrectified model built around a nominal rectified rig: both cameras with f and
/// principal point near the nominal ones (a few pixels off), radial/tangential distortion
/// (k1 = `k1`, small k2, p1, p2), and the right camera rotated by `rotation_deg` about an oblique
/// axis, T = (-b, small, small). R1 R2 P1 P2 are left empty (stereoRectify fills them in
/// Rectifier::create).
StereoModel syntheticStereoModel(const StereoRig& nominal, double k1 = -0.15,
                                 double rotation_deg = 1.5);

/// The inverse warp of a rectifier: raw(q) = rectified(rect(q)) where rect(q) maps a raw pixel
/// through the model (undistort with K, D; rotate by R1/R2; project with P1/P2). Raw pixels whose
/// ray falls outside the rectified image are black. The maps are built once, on construction.
class Unrectifier {
 public:
  explicit Unrectifier(const Rectifier& rectifier);
  void apply(const cv::Mat& rect_left, const cv::Mat& rect_right, cv::Mat* raw_left,
             cv::Mat* raw_right) const;

 private:
  cv::Mat map_x_[2], map_y_[2];  // raw pixel -> rectified pixel (CV_32FC1)
};

/// Rectifier::create(model, rectified size) then Unrectifier::apply. False with *why (may be
/// null) when the model is unusable or the images differ in size.
bool unrectifyPair(const StereoModel& model, const cv::Mat& rect_left, const cv::Mat& rect_right,
                   cv::Mat* raw_left, cv::Mat* raw_right, std::string* why);

}  // namespace nbv::test
