#include "nbv/planning/nbv.hpp"

#include <Eigen/LU>
#include <cassert>

namespace nbv {

const char* toString(Objective o) {
  return o == Objective::Supremum ? "supremum" : "centroid";
}

std::optional<Objective> parseObjective(const std::string& name) {
  for (Objective o : {Objective::Supremum, Objective::Centroid})
    if (name == toString(o)) return o;
  return std::nullopt;
}

int mostUncertain(const std::vector<TargetEstimate>& estimates) {
  int worst = 0;
  for (int i = 1; i < static_cast<int>(estimates.size()); ++i)
    if (estimates[i].cov.trace() > estimates[worst].cov.trace()) worst = i;
  return worst;
}

ObjectiveTarget selectObjectiveTarget(Objective o, const Pose2& pose,
                                      const std::vector<TargetEstimate>& estimates) {
  assert(!estimates.empty() && "an objective needs at least one estimated target");
  ObjectiveTarget t;
  if (o == Objective::Supremum) {
    const int worst = mostUncertain(estimates);
    t.index = worst;
    t.x_G = estimates[worst].mean;
    t.prior_G = estimates[worst].cov;
  } else {
    for (const auto& e : estimates) {
      t.x_G += e.mean;
      t.prior_G += e.cov;
    }
    const double n = static_cast<double>(estimates.size());
    t.x_G /= n;
    t.prior_G /= n;
  }
  // The centroid of the relative positions is the relative position of the global centroid.
  t.p_cam = pose.toCamera(t.x_G);
  return t;
}

double fusedTrace(const StereoRig& rig, const PixelNoise& noise, const Mat2& prior_G,
                  const Mat2& R_CtoG, const Vec2& p_cam, Vec2* grad_p) {
  const Mat2 P = R_CtoG.transpose() * prior_G * R_CtoG;
  Mat2 dU_dx, dU_dz;
  const Mat2 U =
      covarianceAt(rig, noise, p_cam, grad_p ? &dU_dx : nullptr, grad_p ? &dU_dz : nullptr);
  const Mat2 U_inv = U.inverse();
  const Mat2 fused = (P.inverse() + U_inv).inverse();  // Lemma 2.1
  if (grad_p) {
    const Mat2 A = U_inv * fused * fused * U_inv;  // eq. (10)
    *grad_p = Vec2((A * dU_dx).trace(), (A * dU_dz).trace());
  }
  return fused.trace();
}

Vec2 nextBestView(const StereoRig& rig, const PixelNoise& noise, const Mat2& prior_G,
                  const Mat2& R_CtoG, const Vec2& p_cam, double max_step) {
  Vec2 g;
  fusedTrace(rig, noise, prior_G, R_CtoG, p_cam, &g);
  const double n = g.norm();
  if (!(n > 0.0) || !std::isfinite(n)) return p_cam;
  return p_cam - (max_step / n) * g;
}

}  // namespace nbv
