// Planar camera pose on SE(2) and the frame conventions of lib/CONVENTIONS.md.
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace nbv {

using Vec2 = Eigen::Vector2d;
using Mat2 = Eigen::Matrix2d;

constexpr double kPi = 3.14159265358979323846;

/// Normalizes an angle to (-pi, pi].
inline double wrapAngle(double a) {
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

/// Rotation from the camera frame (x right, z forward) to the global frame (x east, y north) for
/// a camera whose optical axis points at heading theta (counter-clockwise from east):
///   R(theta) = [[sin theta, cos theta], [-cos theta, sin theta]]
/// Columns: the camera x axis and the camera z axis in global coordinates. R = Rot(theta - pi/2),
/// so R exp(w [[0,-1],[1,0]]) = R(theta + w): integrating the heading keeps R exactly in SO(2).
inline Mat2 rotationCtoG(double theta) {
  const double s = std::sin(theta), c = std::cos(theta);
  Mat2 R;
  R << s, c, -c, s;
  return R;
}

/// Camera pose: position r (metres, global frame) and heading theta (radians).
struct Pose2 {
  Vec2 r = Vec2::Zero();
  double theta = 0.0;

  Mat2 R_CtoG() const { return rotationCtoG(theta); }
  /// Eq. (2): x_global = R p_cam + r.
  Vec2 toGlobal(const Vec2& p_cam) const { return R_CtoG() * p_cam + r; }
  /// Inverse of eq. (2): p_cam = R^T (x_global - r).
  Vec2 toCamera(const Vec2& x_global) const { return R_CtoG().transpose() * (x_global - r); }
};

}  // namespace nbv
