#include "nbv/stereo/shared_errors.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace nbv {

bool CalibrationUncertainty::isZero() const {
  return baseline_rel == 0 && focal_rel == 0 && principal_point_px == 0 &&
         vertical_misalignment_px == 0 && horizontal_misalignment_px == 0 &&
         residual_distortion_px == 0;
}

bool CalibrationUncertainty::isValid(const std::string& prefix, std::string* why) const {
  const struct {
    const char* key;
    double v, max;
  } fields[] = {{"baseline_rel", baseline_rel, 0.1},
                {"focal_rel", focal_rel, 0.1},
                {"principal_point_px", principal_point_px, 50.0},
                {"vertical_misalignment_px", vertical_misalignment_px, 50.0},
                {"horizontal_misalignment_px", horizontal_misalignment_px, 50.0},
                {"residual_distortion_px", residual_distortion_px, 50.0}};
  for (const auto& f : fields)
    if (!(std::isfinite(f.v) && f.v >= 0.0 && f.v <= f.max)) {
      if (why) {
        std::ostringstream msg;
        msg << "key '" << prefix << f.key << "' must be a standard deviation in 0 .. " << f.max
            << ", got " << f.v;
        *why = msg.str();
      }
      return false;
    }
  return true;
}

CalibrationUncertainty defaultCalibrationUncertainty() {
  CalibrationUncertainty c;
  c.baseline_rel = 0.001;
  c.focal_rel = 0.001;
  c.principal_point_px = 0.3;
  c.vertical_misalignment_px = 0.1;
  c.horizontal_misalignment_px = 0.1;
  c.residual_distortion_px = 0.2;
  return c;
}

SharedVec SharedErrors::variances() const {
  const CalibrationUncertainty& c = calibration;
  const double h = odometry.heading_drift_deg_per_m * kPi / 180.0;
  SharedVec v;
  v << c.baseline_rel, c.focal_rel, c.principal_point_px, c.horizontal_misalignment_px,
      c.residual_distortion_px, odometry.scale_drift, h;
  return v.cwiseProduct(v);
}

void PoseSensitivity::advance(const Pose2& from, const Pose2& to) {
  const Vec2 p = from.toCamera(to.r);
  const Mat2 R = from.R_CtoG();
  Mat2 J;
  J << 0.0, -1.0, 1.0, 0.0;
  const Vec2 Rp = R * p, RJp = R * J * p;
  const Eigen::Matrix<double, 1, 2> Gt = G.row(2);
  G.block<2, 1>(0, 0) += Rp;
  G.topRows<2>() += RJp * Gt;
  G(2, 1) += p.norm();
}

double cornerShiftPerK1(const StereoRig& rig) {
  const double rx = std::max(rig.cx, rig.image_width - rig.cx) / rig.focal_px;
  const double ry = std::max(rig.cy, rig.image_height - rig.cy) / rig.focal_px;
  const double r = std::hypot(rx, ry);
  return rig.focal_px * r * r * r;
}

CalibrationUncertainty calibrationUncertaintyOf(const CalibrationFitDeviations& d,
                                                const StereoRig& rect) {
  CalibrationUncertainty u;
  const auto rel = [](double sd, double v) { return v > 0 ? sd / v : 0.0; };
  for (const auto& e : d.eyes) {
    u.focal_rel = std::max({u.focal_rel, rel(e.sd_fx, e.fx), rel(e.sd_fy, e.fy)});
    u.principal_point_px = std::max({u.principal_point_px, e.sd_cx, e.sd_cy});
    u.residual_distortion_px = std::max(u.residual_distortion_px, e.sd_k1 * cornerShiftPerK1(rect));
  }
  u.baseline_rel = rel(d.sd_baseline_m, d.baseline_m);
  u.vertical_misalignment_px = d.sd_pitch_rad * rect.focal_px;
  u.horizontal_misalignment_px = d.sd_yaw_rad * rect.focal_px;
  for (double* r : {&u.baseline_rel, &u.focal_rel}) *r = std::min(*r, 0.1);
  for (double* px : {&u.principal_point_px, &u.vertical_misalignment_px,
                     &u.horizontal_misalignment_px, &u.residual_distortion_px})
    *px = std::min(*px, 50.0);
  return u;
}

SharedJacobian columnSensitivity(const StereoRig& rig, const Mat2& R, const Vec2& p, double u_left,
                                 double u_right, double v, const PoseSensitivity* G) {
  const double f = rig.focal_px, hb = 0.5 * rig.baseline_m;
  const double xl = u_left - rig.cx, xr = u_right - rig.cx, d = u_left - u_right;
  const double dy2 = (v - rig.cy) * (v - rig.cy);
  const double k = 1.0 / (f * f * cornerShiftPerK1(rig));
  SharedJacobian H = SharedJacobian::Zero();
  H.col(0) << 0.5 * d, -0.5 * d;
  H.col(1) << xl, xr;
  H.col(2) << 1.0, 1.0;
  H.col(3) << 0.0, 1.0;
  H.col(4) << -xl * (xl * xl + dy2) * k, -xr * (xr * xr + dy2) * k;
  if (G) {
    const double z = p.y();
    Mat2 J_u_p;
    J_u_p << f / z, -f * (p.x() + hb) / (z * z), f / z, -f * (p.x() - hb) / (z * z);
    Eigen::Matrix<double, 2, 3> D;  // d(u_L, u_R) / d(r_x, r_y, theta)
    D.leftCols<2>() = -J_u_p * R.transpose();
    D.col(2) = J_u_p * Vec2(p.y(), -p.x());  // J^T p
    H.rightCols<2>() = D * G->G;
  }
  return H;
}

}  // namespace nbv
