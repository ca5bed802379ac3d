#include "nbv/filter/fusion.hpp"

#include <Eigen/LU>
#include <limits>
#include <sstream>

#include "nbv/filter/cell_fusion.hpp"
#include "nbv/filter/convex_polygon.hpp"
#include "nbv/filter/subpixel_fusion.hpp"

namespace nbv {

const char* toString(Fusion f) {
  switch (f) {
    case Fusion::Kalman:
      return "kalman";
    case Fusion::Cells:
      return "cells";
    case Fusion::Subpixel:
      return "subpixel";
  }
  return "?";
}

std::optional<Fusion> parseFusion(const std::string& name) {
  if (name == "kalman") return Fusion::Kalman;
  if (name == "cells") return Fusion::Cells;
  if (name == "subpixel") return Fusion::Subpixel;
  return std::nullopt;
}

std::optional<std::vector<Fusion>> parseFusions(const std::string& list, std::string* why) {
  std::vector<Fusion> out;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const auto f = parseFusion(name);
    if (!f) {
      if (why) *why = "unknown fusion '" + name + "' (kalman, cells, subpixel)";
      return std::nullopt;
    }
    for (Fusion g : out)
      if (g == *f) {
        if (why) *why = "fusion '" + name + "' given twice";
        return std::nullopt;
      }
    out.push_back(*f);
  }
  if (out.empty()) {
    if (why) *why = "no fusion given";
    return std::nullopt;
  }
  return out;
}

bool TargetSet::contains(const Vec2& x, double tol) const {
  return ConvexPolygon(polygon).contains(x, tol);
}

bool FusionMap::candidateSensitivity(const Pose2& pose, const Mat2& R, const Vec2& x,
                                     SharedJacobian* H) const {
  const Vec2 p = R.transpose() * (x - pose.r);
  if (!(p.y() > 0.0)) return false;
  const StereoColumns u = project(shared_rig_, p);
  const PoseSensitivity G = sens_.advanced(sens_pose_, pose);
  *H = columnSensitivity(shared_rig_, R, p, u.u_left, u.u_right, shared_rig_.cy, &G);
  return true;
}

namespace {
/// J_c = R J_p_x H: the position sensitivity of a triangulation at columns (x_L, x_R) (eq. 1).
SharedJacobian positionSensitivity(const StereoRig& rig, const Mat2& R, double x_left,
                                   double x_right, const SharedJacobian& H) {
  Mat2 J;
  if (!triangulate(rig, x_left, x_right, &J)) return SharedJacobian::Zero();
  return R * J * H;
}

Mat2 symmetric(const Mat2& A) {
  return 0.5 * (A + A.transpose());
}
}  // namespace

const TargetEstimate& KalmanFusion::update(int id, const Observation& obs) {
  TargetEstimate& est = estimates_[id];
  if (!shared_ || !obs.shared) {
    est = fuse(est, obs.m.x_G, obs.m.U_G);
    return est;
  }
  // (K1): eq. (3)-(6) on the pixel part P, the sensitivity S beside it.
  Shared& sh = shared_state_[id];
  const SharedJacobian Jc =
      positionSensitivity(rig_, obs.pose.R_CtoG(), obs.m.x_left, obs.m.x_right, obs.H_shared);
  TargetEstimate pixel{est.mean, sh.P, est.updates};
  if (est.updates == 0) {
    sh.S = Jc;
  } else {
    const Mat2 W = sh.P * (sh.P + obs.m.U_G).inverse();
    sh.S = (Mat2::Identity() - W) * sh.S + W * Jc;
  }
  pixel = fuse(pixel, obs.m.x_G, obs.m.U_G);
  sh.P = pixel.cov;
  est.mean = pixel.mean;
  est.updates = pixel.updates;
  est.cov_shared = symmetric(sharedCovariance(sh.S, shared_var_));
  est.cov = sh.P + est.cov_shared;
  return est;
}

std::optional<Mat2> KalmanFusion::predictCovariance(int id, const Pose2& pose) const {
  const TargetEstimate* e = find(id);
  if (!e) return std::nullopt;
  const Vec2 p = pose.toCamera(e->mean);
  if (!(p.y() > 0.0)) return std::nullopt;
  const Mat2 R = pose.R_CtoG();
  const Mat2 U_m = R * covarianceAt(rig_, noise_, p) * R.transpose();
  const auto sh = shared_ ? shared_state_.find(id) : shared_state_.end();
  if (sh == shared_state_.end()) return fusedCovariance(e->cov, U_m);  // eq. (8)
  // (K2)
  SharedJacobian H;
  if (!candidateSensitivity(pose, R, e->mean, &H)) return std::nullopt;
  const StereoColumns u = project(rig_, p);
  const SharedJacobian Jc =
      positionSensitivity(rig_, R, u.u_left - rig_.cx, u.u_right - rig_.cx, H);
  const Mat2& P = sh->second.P;
  const Mat2 W = P * (P + U_m).inverse();
  const SharedJacobian S = (Mat2::Identity() - W) * sh->second.S + W * Jc;
  return Mat2(symmetric(fusedCovariance(P, U_m) + sharedCovariance(S, shared_var_)));
}

double nees(const Vec2& e, const Mat2& P) {
  const double det = P(0, 0) * P(1, 1) - P(0, 1) * P(1, 0);
  if (!(P(0, 0) > 0.0) || !(det > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  // P^-1 = [[p11, -p01], [-p10, p00]] / det
  return (P(1, 1) * e.x() * e.x() - (P(0, 1) + P(1, 0)) * e.x() * e.y() + P(0, 0) * e.y() * e.y()) /
         det;
}

std::unique_ptr<FusionMap> makeFusion(Fusion f, const StereoRig& rig, const CellOptions& cells,
                                      const DetectorNoise& noise, const PixelNoise& pixel) {
  if (f == Fusion::Cells) return std::make_unique<CellFusion>(rig, cells);
  if (f == Fusion::Subpixel) return std::make_unique<SubpixelFusionMap>(rig, noise);
  return std::make_unique<KalmanFusion>(rig, pixel);
}

}  // namespace nbv
