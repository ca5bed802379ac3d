// Stereo rectification of unrectified recorded images (OpenCV calib3d) and the rectified rig it
// implies.
//
// Pixel conventions. OpenCV's camera matrices (K1, K2, P1, P2) put the centre of pixel i at
// coordinate i; nbv (lib/CONVENTIONS.md) puts it at i + 0.5. rectifiedRig() therefore
// reports cx = P1(0,2) + 0.5 and cy = P1(1,2) + 0.5, and the point functions below take and return
// nbv-convention pixel coordinates. Focal length and baseline do not depend on the convention.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/io/rig_file.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Rectifies pairs of one stereo model. Built once (the maps cost one full-image pass each), then
/// rectify() is a pair of cv::remap calls. Copyable; the maps are shared (cv::Mat semantics).
class Rectifier {
 public:
  /// Builds the rectification of `model` for images of `image_size`.
  ///  - If the model holds R1 R2 P1 P2, they are used as given.
  ///  - Otherwise cv::stereoRectify(K1, D1, K2, D2, size, R, T, ..., CALIB_ZERO_DISPARITY,
  ///    alpha = 0) computes them (alpha 0: the rectified images hold valid pixels only); for the
  ///    equidistant model cv::fisheye::stereoRectify(..., CALIB_ZERO_DISPARITY, balance = 0).
  ///    The maps and point functions use cv::fisheye's for that model.
  /// The rectified model must be horizontal (P2(1,3) = 0) with the right camera at +x of the left
  /// one (T_x < 0, so baseline > 0), the layout of nbv's rig. Otherwise std::nullopt and
  /// *why names the offending matrix.
  static std::optional<Rectifier> create(const StereoModel& model, cv::Size image_size,
                                         std::string* why);

  /// Rectifies a raw pair with cv::remap (bilinear, constant black border). Inputs must have
  /// imageSize(); any type cv::remap supports (8U/16U/32F, 1 to 4 channels). Outputs are
  /// allocated by OpenCV; they must not alias the inputs.
  void rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_out,
               cv::Mat* right_out) const;

  /// The rectified rig of nbv: image size as given, f = P1(0,0), cx = P1(0,2) + 0.5,
  /// cy = P1(1,2) + 0.5 and, because P2(0,3) = f T'_x with T'_x = -b the rectified baseline,
  ///   b = -P2(0,3) / P2(0,0)   (in the units of T; nbv expects metres).
  StereoRig rectifiedRig() const;

  /// Maps a raw pixel of one eye (i = eyeIndex(eye): camera 0 left, 1 right) to the rectified
  /// image (nbv pixel convention both sides): q_rect = P_i[:, 0:3] R_i undistort(K_i, D_i, q_raw).
  cv::Point2d rawToRectified(Eye eye, cv::Point2d raw_px) const;
  /// rawToRectified for many points at once, in OpenCV's convention (pixel i centred at i) on
  /// both sides: cv::undistortPoints (cv::fisheye's for that model) with R_i and P_i.
  void rawToRectifiedCv(Eye eye, const std::vector<cv::Point2f>& raw,
                        std::vector<cv::Point2f>* rect) const;
  /// The inverse: the rectified pixel's ray R_i^T P_i[:, 0:3]^-1 (u, v, 1) projected with K_i, D_i.
  cv::Point2d rectifiedToRaw(Eye eye, cv::Point2d rect_px) const;

  cv::Size imageSize() const { return size_; }
  /// True for the equidistant (fisheye) model: cv::fisheye functions throughout.
  bool fisheye() const { return fisheye_; }
  const cv::Mat& R1() const { return R_[0]; }
  const cv::Mat& R2() const { return R_[1]; }
  const cv::Mat& P1() const { return P_[0]; }
  const cv::Mat& P2() const { return P_[1]; }

 private:
  Rectifier() = default;
  // The steps of create(): R_, P_ (the model's own, else stereoRectify's) and the remap tables.
  bool computeRectification(const StereoModel& model, const cv::Mat& R, const cv::Mat& T,
                            std::string* why);
  void computeMaps();
  // Raw pixels (OpenCV convention) to rectified ones of camera i: cv::undistortPoints or
  // cv::fisheye::undistortPoints with R_i, P_i.
  template <typename Point>
  void undistort(int i, const std::vector<Point>& raw, std::vector<Point>* rect) const;
  cv::Size size_;
  bool fisheye_ = false;
  cv::Mat K_[2], D_[2], R_[2], P_[2];  // CV_64F
  cv::Mat map_x_[2], map_y_[2];        // rectified pixel -> raw pixel (CV_32FC1)
};

/// nbv's rectified rig from OpenCV's rectified projections P1, P2 (CV_64F, 3x4; stereoRectify's
/// layout): f = P1(0,0); cx = P1(0,2) + 0.5 and cy = P1(1,2) + 0.5 (OpenCV puts pixel centres at
/// i, nbv at i + 0.5); P2(0,3) = f T'_x with T'_x = -b, so the baseline b = |P2(0,3) / P2(0,0)|
/// (in the units of T; nbv expects metres); image size as given. Checks nothing.
StereoRig rigFromProjections(const cv::Mat& P1, const cv::Mat& P2, cv::Size image_size);

}  // namespace nbv
