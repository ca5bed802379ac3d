#include "nbv/planning/potential.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace nbv {

double fovConstraint(const StereoRig& rig, const Vec2& r, const Mat2& R, const Vec2& x_i,
                     Vec2* grad_r, Mat2* negGrad_R) {
  const double alpha = rig.alpha(), c = rig.fovApexDepth(), a2 = alpha * alpha;
  const Vec2 d = x_i - r;
  const Vec2 q = R.transpose() * d;  // (e1^T R^T d, e2^T R^T d)
  const double depth = q.y() - c;
  if (grad_r) *grad_r = 2.0 * q.x() * R.col(0) - 2.0 * a2 * depth * R.col(1);
  if (negGrad_R) {
    // e_k d^T R - R^T d e_k^T = e_k q^T - q e_k^T.
    const Vec2 e1(1.0, 0.0), e2(0.0, 1.0);
    *negGrad_R = a2 * depth * (e2 * q.transpose() - q * e2.transpose()) -
                 q.x() * (e1 * q.transpose() - q * e1.transpose());
  }
  return a2 * depth * depth - q.x() * q.x();
}

double signedFovConstraint(const StereoRig& rig, const Pose2& pose, const Vec2& x_i) {
  return signedFovConstraint(rig, pose, pose.R_CtoG(), x_i);
}

double signedFovConstraint(const StereoRig& rig, const Pose2& pose, const Mat2& R,
                           const Vec2& x_i) {
  const double g = fovConstraint(rig, pose.r, R, x_i);
  return inCommonView(rig, R.transpose() * (x_i - pose.r)) ? g : -std::abs(g);  // toCamera
}

double viewPotential(const StereoRig& rig, const ViewGoal& goal, double rho, const Vec2& r,
                     const Mat2& R, Vec2* grad_r, Mat2* negGrad_R, double* min_g) {
  const Vec2 e = R * goal.p_nbv - goal.x_o + r;
  double value = e.squaredNorm();  // eq. (11)
  if (grad_r) *grad_r = 2.0 * e;   // eq. (17)
  if (negGrad_R) {
    const Vec2 rx = r - goal.x_o;  // eq. (15)
    *negGrad_R = goal.p_nbv * rx.transpose() * R - R.transpose() * rx * goal.p_nbv.transpose();
  }
  double gmin = std::numeric_limits<double>::infinity();
  Vec2 gr;
  Mat2 gR;
  for (const Vec2& x : goal.targets) {
    const double g = fovConstraint(rig, r, R, x, grad_r ? &gr : nullptr, negGrad_R ? &gR : nullptr);
    gmin = std::min(gmin, g);
    if (!(g > 0.0)) {
      value = std::numeric_limits<double>::infinity();
      continue;
    }
    const double w = rho / (g * g);
    value += rho / g;                     // eq. (13)
    if (grad_r) *grad_r -= w * gr;        // eq. (19a)
    if (negGrad_R) *negGrad_R -= w * gR;  // eq. (19b)
  }
  if (min_g) *min_g = gmin;
  return value;
}

bool FlowOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  if (!(rho >= 0.0) || !std::isfinite(rho))
    msg << "rho must be finite and >= 0, got " << rho;
  else if (!(max_travel_m > 0.0))
    msg << "the step must be positive, got " << max_travel_m << " m";
  else if (!(dt > 0.0))
    msg << "dt must be positive, got " << dt;
  else if (max_substeps < 1)
    msg << "max_substeps must be >= 1, got " << max_substeps;
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

FlowResult flowToView(const StereoRig& rig, const ViewGoal& goal, const Pose2& start,
                      const FlowOptions& opt) {
  FlowResult out;
  out.pose = start;
  Mat2 R = start.R_CtoG();
  // The gradients at the current pose: at the start, then those of each accepted step.
  Vec2 grad_r, next_grad_r;
  Mat2 G, next_G;
  viewPotential(rig, goal, opt.rho, start.r, R, &grad_r, &G, &out.min_g);
  const double realized2 = opt.realized_m * opt.realized_m;
  for (int k = 0; k < opt.max_substeps; ++k) {
    if ((R * goal.p_nbv - goal.x_o + out.pose.r).squaredNorm() < realized2) {
      out.realized = true;
      break;
    }
    const double remaining = opt.max_travel_m - out.travel_m;
    if (remaining <= 1e-15) break;
    const Vec2 v = -grad_r;    // eq. (14a)
    const double w = G(1, 0);  // eq. (14b): R' = R G, G = [[0, -w], [w, 0]]
    const double speed = v.norm();
    double dt = opt.dt;
    if (speed * dt > remaining) dt = remaining / speed;
    bool accepted = false;
    for (int halvings = 0; halvings < 30 && !accepted; ++halvings, dt *= 0.5) {
      Pose2 next{out.pose.r + dt * v, wrapAngle(out.pose.theta + dt * w)};
      const Mat2 Rn = next.R_CtoG();
      double gmin;
      viewPotential(rig, goal, opt.rho, next.r, Rn, &next_grad_r, &next_G, &gmin);
      if (gmin > 0.0 || goal.targets.empty()) {
        out.travel_m += std::min(dt * speed, remaining);
        out.pose = next;
        out.min_g = gmin;
        R = Rn;
        grad_r = next_grad_r;
        G = next_G;
        accepted = true;
      }
    }
    ++out.substeps;
    if (!accepted) break;
  }
  if (!out.realized)
    out.realized = (R * goal.p_nbv - goal.x_o + out.pose.r).squaredNorm() < realized2;
  return out;
}

}  // namespace nbv
