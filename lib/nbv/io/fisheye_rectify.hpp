// Rectification of an equidistant (Kannala-Brandt, cv::fisheye) stereo pair to nbv's pinhole
// rig, at a focal length that keeps the lens's resolution at the image centre.
//
// The raw model (cv::fisheye's Kannala-Brandt with four coefficients): a point (x, y, z) of a
// camera's frame has a = x / z, b = y / z, r = sqrt(a^2 + b^2), theta = atan(r),
//   theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8),
//   u = fx theta_d a / r + cx,   v = fy theta_d b / r + cy.
// At the centre du/dtheta = fx, and a pinhole camera u = f tan(theta) + c has du/dtheta = f at
// theta = 0: the rectified focal length f = fx keeps the resolution at the centre (cv::fisheye::
// stereoRectify instead fits the whole lens into the image, which shrinks a wide lens's centre
// several times and a 180-degree lens's to nothing).
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace nbv {

/// The widest horizontal field of view a rectified (pinhole) image may have, degrees: a pinhole
/// image stretches a ray at angle theta from the axis by 1 / cos^2(theta) and cannot hold
/// 180 degrees at all (tan 90 deg is infinite); beyond 150 degrees the edges are stretched more
/// than 15 times.
constexpr double kMaxFisheyeRectifiedFovDeg = 150.0;

/// The rectification fisheyeRectification chose.
struct FisheyeRectification {
  cv::Mat R1, R2, P1, P2;   ///< CV_64F, OpenCV's layout (stereoRectify's)
  double raw_focal_px = 0;  ///< mean of the raw fx, fy of both cameras
  double focal_px = 0;      ///< the rectified focal length
  double fov_deg = 0;       ///< the rectified images' horizontal field of view
};

/// Rectifies the equidistant pair K1 D1 K2 D2 (D: k1..k4) with x1 = R x0 + T for images of `size`:
///  - R1, R2: cv::fisheye::stereoRectify's rotations (CALIB_ZERO_DISPARITY; they do not depend on
///    its balance and fov_scale, which only scale P);
///  - f = raw_focal_px when fov_deg is 0, else f = (w / 2) / tan(fov_deg / 2);
///  - P1 = [f 0 cx' 0; 0 f cy' 0; 0 0 1 0] with the principal point at the image centre,
///    cx' = (w - 1) / 2, cy' = (h - 1) / 2 (OpenCV's pixel convention), and P2 = P1 except
///    P2(0,3) = f t'_x with t' = R2 T the right camera's position in the rectified left frame
///    (t'_y = t'_z = 0 by construction: checked).
/// False with *why naming the problem when the field of view (asked for, or implied by f) is more
/// than kMaxFisheyeRectifiedFovDeg, or OpenCV rejects the model.
bool fisheyeRectification(const cv::Mat& K1, const cv::Mat& D1, const cv::Mat& K2,
                          const cv::Mat& D2, const cv::Mat& R, const cv::Mat& T, cv::Size size,
                          double fov_deg, FisheyeRectification* out, std::string* why);

}  // namespace nbv
