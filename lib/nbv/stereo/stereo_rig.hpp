// Rectified stereo rig: projection, pixel quantization, triangulation (eq. 1) and its covariance
// (eq. 7). Pure math: no images, files or OpenGL.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nbv/geometry/pose2.hpp"

namespace nbv {

/// Largest image side nbv accepts (px): bounds memory and keeps pixel arithmetic inside int.
constexpr int kMaxImageSide = 16384;

/// Largest image the detector, the renderer and the PNG reader take, px per eye (4096 x 4096):
/// it bounds the memory of one frame (lib/doc/robustness.md states the bound and how it was
/// measured). Rig files may describe larger cameras (up to kMaxImageSide per side) for the
/// commands that do not detect (nbv rig, simulate, render-board).
constexpr long long kMaxFramePixels = 4096LL * 4096LL;

/// Smallest image side nbv accepts for a camera (px): a tag needs about 10 px across, and a
/// 1-pixel camera measures nothing (every column is the same pixel).
constexpr int kMinImageSide = 16;

/// The physical range of a stereo baseline, metres (rigs of every tool nbv reads).
constexpr double kMinBaselineM = 1e-3;
constexpr double kMaxBaselineM = 2.0;
/// The range of the horizontal field of view 2 atan(w / 2f), degrees.
constexpr double kMinFovDeg = 0.5;
constexpr double kMaxFovDeg = 175.0;

/// Rectified rig: left and right cameras at camera-frame x = -b/2 and +b/2, parallel optical axes,
/// identical intrinsics. Defaults are the paper's (Sec. V): 1024x768, 70 deg horizontal field of
/// view (f = 512 / tan 35 deg), b = 5 cm.
struct StereoRig {
  int image_width = 1024;
  int image_height = 768;
  double focal_px = 512.0 / std::tan(35.0 * kPi / 180.0);  ///< f, pixels
  double cx = 512.0;                                       ///< principal point column, pixels
  double cy = 384.0;                                       ///< principal point row, pixels
  double baseline_m = 0.05;                                ///< b, metres

  /// alpha = tan(phi / 2) of eq. (12): half the image width over f.
  double alpha() const { return 0.5 * image_width / focal_px; }
  /// c = b / (2 alpha) of eq. (12): depth of the apex of the common field of view.
  double fovApexDepth() const { return baseline_m / (2.0 * alpha()); }
  /// True when the rig is usable; otherwise *why names the offending value.
  bool isValid(std::string* why = nullptr) const;
};

/// The plausibility check of every rig that enters nbv (its own rig files, other tools' files,
/// the options of simulate): isValid, and physically sensible values: image sides of at least
/// kMinImageSide px, a baseline in [kMinBaselineM, kMaxBaselineM], a horizontal field of view
/// in [kMinFovDeg, kMaxFovDeg], the principal point inside the image. Otherwise false, *why
/// naming the value and the range ("baseline_m 1e+300 m is outside 0.001 .. 2 m").
bool checkPlausibleRig(const StereoRig& rig, std::string* why = nullptr);
/// The baseline part of checkPlausibleRig (readers of other tools' files add the unit remedy).
bool plausibleBaselineM(double baseline_m);

/// Pixel noise of eq. (7): Q = diag(sigma_L^2, sigma_R^2), pixels. 0.25 px is the paper's value.
struct PixelNoise {
  double sigma_left = 0.25;
  double sigma_right = 0.25;
  Mat2 Q() const { return Vec2(sigma_left * sigma_left, sigma_right * sigma_right).asDiagonal(); }
};

/// The centre of the pixel holding continuous column u: floor(u) + 0.5 (pixel i covers [i, i+1)).
inline double quantize(double u) {
  return std::floor(u) + 0.5;
}

/// Continuous image columns of a camera-frame point p = (x, z), z > 0:
///   u_L = f (x + b/2) / z + cx,  u_R = f (x - b/2) / z + cx.
struct StereoColumns {
  double u_left = 0.0;
  double u_right = 0.0;
};
StereoColumns project(const StereoRig& rig, const Vec2& p_cam);

/// The columns spanned by global points x + offset seen from `pose`, per eye (0 left, 1 right):
/// lo[e] and hi[e] the least and greatest u_e of project(). False (lo, hi unspecified) when a
/// point is not in front of the rig (z <= 0).
/// The same with pose.R_CtoG() given (R_CtoG): one rotation for many calls at one pose.
bool columnSpan(const StereoRig& rig, const Pose2& pose, const Mat2& R_CtoG,
                const std::vector<Vec2>& points, const Vec2& offset, double lo[2], double hi[2]);
bool columnSpan(const StereoRig& rig, const Pose2& pose, const std::vector<Vec2>& points,
                const Vec2& offset, double lo[2], double hi[2]);

/// True when p lies in the common field of view of both cameras and in front of them:
/// z > c and |x| < alpha (z - c), i.e. g(p) > 0 of eq. (12) on the forward branch. With a margin,
/// both columns must also stay margin_px inside the image: |x| < alpha (z - c) - margin_px z / f.
bool inCommonView(const StereoRig& rig, const Vec2& p_cam, double margin_px = 0.0);

/// Eq. (1): p(x_L, x_R) = [ b (x_L + x_R) / (2 d),  b f / d ],  d = x_L - x_R,
/// with x_* = column - cx. Valid only for d > 0; otherwise std::nullopt and *why says so.
/// J_p_x (optional) receives the Jacobian of p with respect to (x_L, x_R):
///   J = b / d^2 [[-x_R, x_L], [-f, f]].
std::optional<Vec2> triangulate(const StereoRig& rig, double x_left, double x_right,
                                Mat2* J_p_x = nullptr, std::string* why = nullptr);

/// Eq. (7) in the camera frame: U_cam = J Q J^T.
Mat2 cameraCovariance(const Mat2& J_p_x, const PixelNoise& noise);

/// The covariance a target at camera-frame position p would have, U_cam(p) = J(p) Q J(p)^T, with
/// J written as a function of p through x_L, x_R = f (x +- b/2) / z:
///   J(p) = z / (f b) [[-(x - b/2), x + b/2], [-z, z]].
/// Optional outputs: dU/dx and dU/dz (used by the gradient of eq. 10). Requires z > 0.
Mat2 covarianceAt(const StereoRig& rig, const PixelNoise& noise, const Vec2& p_cam,
                  Mat2* dU_dx = nullptr, Mat2* dU_dz = nullptr);

/// One triangulated target: the pixel coordinates of eq. (1), the camera-frame position and the
/// global-frame position and covariance of eqs. (2) and (7).
struct StereoMeasurement {
  double u_left = 0.0, u_right = 0.0;  ///< continuous columns (detected or projected)
  double x_left = 0.0, x_right = 0.0;  ///< quantized coordinates of eq. (1): quantize(u) - cx
  Vec2 p_cam = Vec2::Zero();           ///< eq. (1)
  Vec2 x_G = Vec2::Zero();             ///< eq. (2)
  Mat2 U_G = Mat2::Zero();             ///< eq. (7): R J Q J^T R^T
};

/// The one measurement path shared by simulated, rendered and recorded frames: quantizes the
/// continuous columns, triangulates and propagates the covariance to the global frame.
/// std::nullopt (with *why) for a disparity <= 0.
std::optional<StereoMeasurement> measureColumns(const StereoRig& rig, const PixelNoise& noise,
                                                const Pose2& pose, double u_left, double u_right,
                                                std::string* why = nullptr);

/// One camera of the rig. The one encoding of an eye in nbv's interfaces; where an array index
/// or a sign is needed, derive it with eyeIndex() or baselineSign().
enum class Eye { Left, Right };

/// Both eyes, left first (the order of eyeIndex).
constexpr Eye kEyes[] = {Eye::Left, Eye::Right};

/// Array index of an eye: 0 left, 1 right (also OpenCV's camera 0/1, the left-first order).
constexpr int eyeIndex(Eye eye) {
  return eye == Eye::Left ? 0 : 1;
}

/// Side of the rig's centre an eye sits on along camera-frame x: -1 left, +1 right.
constexpr double baselineSign(Eye eye) {
  return eye == Eye::Left ? -1.0 : 1.0;
}

/// Lower-case name of an eye: "left" or "right".
constexpr const char* toString(Eye eye) {
  return eye == Eye::Left ? "left" : "right";
}

/// Camera-frame x of an eye's optical centre: baselineSign(eye) b/2, i.e. -b/2 (left) or +b/2.
inline double eyeOffset(const StereoRig& rig, Eye eye) {
  return baselineSign(eye) * 0.5 * rig.baseline_m;
}

}  // namespace nbv
