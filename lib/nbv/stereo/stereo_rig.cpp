#include "nbv/stereo/stereo_rig.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace nbv {

bool StereoRig::isValid(std::string* why) const {
  std::ostringstream msg;
  if (image_width <= 0 || image_height <= 0 || image_width > kMaxImageSide ||
      image_height > kMaxImageSide)
    msg << "image size must be positive and at most " << kMaxImageSide << " px per side, got "
        << image_width << "x" << image_height;
  else if (!(focal_px > 0.0) || !std::isfinite(focal_px))
    msg << "focal_px must be positive and finite, got " << focal_px;
  else if (!(baseline_m > 0.0) || !std::isfinite(baseline_m))
    msg << "baseline_m must be positive and finite, got " << baseline_m;
  else if (!std::isfinite(cx) || !std::isfinite(cy))
    msg << "principal point must be finite, got (" << cx << ", " << cy << ")";
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

bool plausibleBaselineM(double b) {
  return b >= kMinBaselineM && b <= kMaxBaselineM;
}

bool checkPlausibleRig(const StereoRig& rig, std::string* why) {
  if (!rig.isValid(why)) return false;
  std::ostringstream msg;
  const double fov_deg = 2.0 * std::atan(0.5 * rig.image_width / rig.focal_px) * 180.0 / kPi;
  if (rig.image_width < kMinImageSide || rig.image_height < kMinImageSide)
    msg << "image size " << rig.image_width << "x" << rig.image_height
        << " px is below the minimum of " << kMinImageSide << " px per side";
  else if (!plausibleBaselineM(rig.baseline_m))
    msg << "baseline_m " << rig.baseline_m << " m is outside " << kMinBaselineM << " .. "
        << kMaxBaselineM << " m";
  else if (!(fov_deg >= kMinFovDeg && fov_deg <= kMaxFovDeg))
    msg << "focal_px " << rig.focal_px << " px gives a horizontal field of view of " << fov_deg
        << " deg on " << rig.image_width << " px, outside " << kMinFovDeg << " .. " << kMaxFovDeg
        << " deg";
  else if (!(rig.cx >= 0.0 && rig.cx <= rig.image_width && rig.cy >= 0.0 &&
             rig.cy <= rig.image_height))
    msg << "principal point (cx, cy) = (" << rig.cx << ", " << rig.cy << ") px is outside the "
        << rig.image_width << "x" << rig.image_height << " px image";
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

StereoColumns project(const StereoRig& rig, const Vec2& p) {
  const double half_b = 0.5 * rig.baseline_m;
  return {rig.focal_px * (p.x() + half_b) / p.y() + rig.cx,
          rig.focal_px * (p.x() - half_b) / p.y() + rig.cx};
}

bool columnSpan(const StereoRig& rig, const Pose2& pose, const std::vector<Vec2>& points,
                const Vec2& offset, double lo[2], double hi[2]) {
  return columnSpan(rig, pose, pose.R_CtoG(), points, offset, lo, hi);
}

bool columnSpan(const StereoRig& rig, const Pose2& pose, const Mat2& R_CtoG,
                const std::vector<Vec2>& points, const Vec2& offset, double lo[2], double hi[2]) {
  lo[0] = lo[1] = std::numeric_limits<double>::infinity();
  hi[0] = hi[1] = -std::numeric_limits<double>::infinity();
  const Mat2 Rt = R_CtoG.transpose();  // Pose2::toCamera, one rotation for all points
  for (const Vec2& x : points) {
    const Vec2 p = Rt * (x + offset - pose.r);
    if (!(p.y() > 0.0)) return false;
    const StereoColumns u = project(rig, p);
    lo[0] = std::min(lo[0], u.u_left);
    hi[0] = std::max(hi[0], u.u_left);
    lo[1] = std::min(lo[1], u.u_right);
    hi[1] = std::max(hi[1], u.u_right);
  }
  return true;
}

bool inCommonView(const StereoRig& rig, const Vec2& p, double margin_px) {
  const double c = rig.fovApexDepth();
  return p.y() > c &&
         std::abs(p.x()) < rig.alpha() * (p.y() - c) - margin_px * p.y() / rig.focal_px;
}

std::optional<Vec2> triangulate(const StereoRig& rig, double x_left, double x_right, Mat2* J_p_x,
                                std::string* why) {
  const double d = x_left - x_right;
  if (!(d > 0.0)) {
    if (why) {
      std::ostringstream msg;
      msg << "disparity " << d << " px <= 0 (x_left " << x_left << ", x_right " << x_right << ")";
      *why = msg.str();
    }
    return std::nullopt;
  }
  const double b = rig.baseline_m, f = rig.focal_px;
  if (J_p_x) {
    const double k = b / (d * d);
    *J_p_x << -k * x_right, k * x_left, -k * f, k * f;
  }
  return Vec2(b * (x_left + x_right) / (2.0 * d), b * f / d);
}

Mat2 cameraCovariance(const Mat2& J, const PixelNoise& noise) {
  return J * noise.Q() * J.transpose();
}

Mat2 covarianceAt(const StereoRig& rig, const PixelNoise& noise, const Vec2& p, Mat2* dU_dx,
                  Mat2* dU_dz) {
  const double b = rig.baseline_m, f = rig.focal_px, x = p.x(), z = p.y();
  const double k = z / (f * b);
  Mat2 M;  // J = k M
  M << -(x - 0.5 * b), x + 0.5 * b, -z, z;
  const Mat2 Q = noise.Q();
  const Mat2 J = k * M;
  const Mat2 U = J * Q * J.transpose();
  if (dU_dx) {
    Mat2 dJ;  // d(kM)/dx = k dM/dx
    dJ << -k, k, 0.0, 0.0;
    const Mat2 A = dJ * Q * J.transpose();
    *dU_dx = A + A.transpose();
  }
  if (dU_dz) {
    Mat2 dM;
    dM << 0.0, 0.0, -1.0, 1.0;
    const Mat2 dJ = M / (f * b) + k * dM;  // d(kM)/dz = (dk/dz) M + k dM/dz
    const Mat2 A = dJ * Q * J.transpose();
    *dU_dz = A + A.transpose();
  }
  return U;
}

std::optional<StereoMeasurement> measureColumns(const StereoRig& rig, const PixelNoise& noise,
                                                const Pose2& pose, double u_left, double u_right,
                                                std::string* why) {
  StereoMeasurement m;
  m.u_left = u_left;
  m.u_right = u_right;
  m.x_left = quantize(u_left) - rig.cx;
  m.x_right = quantize(u_right) - rig.cx;
  Mat2 J;
  const auto p = triangulate(rig, m.x_left, m.x_right, &J, why);
  if (!p) return std::nullopt;
  m.p_cam = *p;
  const Mat2 R = pose.R_CtoG();
  m.x_G = R * m.p_cam + pose.r;
  m.U_G = R * cameraCovariance(J, noise) * R.transpose();
  return m;
}

}  // namespace nbv
