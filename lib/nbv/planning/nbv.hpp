// The next best view in the camera (relative) frame: Sec. III, eq. (8)-(10).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nbv/filter/target_estimate.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// What the next best view minimizes (Problem 1): which fused uncertainty. How the camera is
/// driven (by the NBV of an objective, a baseline or the oracle) is a planning Method
/// (planner.hpp).
enum class Objective {
  Supremum,  ///< tr of the worst-localized target's fused covariance
  Centroid,  ///< tr of the average fused covariance, through a virtual target at the centroid
};

/// "supremum" or "centroid".
const char* toString(Objective o);
/// The objective named by toString(); std::nullopt for any other name.
std::optional<Objective> parseObjective(const std::string& name);

/// The target "o" of an objective at observation k: its relative position, its predicted
/// (prior) covariance U_{o,k+1|k} in the global frame and its estimated global position x_hat_o.
struct ObjectiveTarget {
  Vec2 p_cam = Vec2::Zero();  ///< p_{o,k} = R^T (x_hat_o - r)
  Mat2 prior_G = Mat2::Zero();
  Vec2 x_G = Vec2::Zero();
  int index = -1;  ///< the worst target's index (supremum), -1 for the centroid
};

/// argmax_j tr U_j: the index of the worst-localized estimate (the first on ties; 0 when there
/// is none).
int mostUncertain(const std::vector<TargetEstimate>& estimates);

/// Supremum: i = argmax_j tr U_j (the worst-localized target). Centroid: the virtual target at
/// p_c = (1/N) sum_i p_i with covariance U_c = (1/N) sum_i U_i (Sec. II). Requires estimates.
ObjectiveTarget selectObjectiveTarget(Objective o, const Pose2& pose,
                                      const std::vector<TargetEstimate>& estimates);

/// Eq. (8): h(p) = tr[(U_prior^-1 + U(p)^-1)^-1], U(p) = R U_cam(p) R^T (eq. 7 as a function of
/// the target's relative position p). Evaluated in the camera frame, where the trace is the same:
/// h = tr[(P^-1 + U_cam(p)^-1)^-1] with P = R^T U_prior R.
/// Eq. (10), the gradient (grad_p, optional):
///   dh/dp_v = tr[U^-1 (P^-1 + U^-1)^-2 U^-1 dU/dp_v],  v in {x, z}.
double fusedTrace(const StereoRig& rig, const PixelNoise& noise, const Mat2& prior_G,
                  const Mat2& R_CtoG, const Vec2& p_cam, Vec2* grad_p = nullptr);

/// Eq. (9): p_{o,k+1} = p_{o,k} - int_0^T dh/dp dtau, with T chosen so that p moves exactly
/// max_step (the paper's 0.1 mm): one normalized gradient step of length max_step. Returns p
/// unchanged where the gradient vanishes.
Vec2 nextBestView(const StereoRig& rig, const PixelNoise& noise, const Mat2& prior_G,
                  const Mat2& R_CtoG, const Vec2& p_cam, double max_step);

}  // namespace nbv
