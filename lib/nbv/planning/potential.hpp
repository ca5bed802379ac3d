// Realizing the next best view in the global frame: Sec. IV, eq. (11)-(19).
#pragma once

#include <vector>

#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Eq. (12), the field-of-view constraint of target i at global position x_i:
///   g_i(r, R) = alpha^2 (e2^T R^T (x_i - r) - c)^2 - (e1^T R^T (x_i - r))^2,
/// alpha = tan(phi/2), c = b / (2 alpha); g_i > 0 iff x_i lies in the common field of view
/// (on the branch in front of the apex, which the flow never leaves since g_i would cross 0).
/// Optional: grad_r, eq. (18), the positive gradient with respect to r,
///   grad_r g_i = 2 (e1^T R^T d) R e1 - 2 alpha^2 (e2^T R^T d - c) R e2,   d = x_i - r;
/// and negGrad_R, eq. (16), the skew-symmetric negative gradient with respect to R,
///   alpha^2 (e2^T R^T d - c)(e2 d^T R - R^T d e2^T) - (e1^T R^T d)(e1 d^T R - R^T d e1^T).
double fovConstraint(const StereoRig& rig, const Vec2& r, const Mat2& R, const Vec2& x_i,
                     Vec2* grad_r = nullptr, Mat2* negGrad_R = nullptr);

/// g_i of eq. (12) at `pose` where x_i is in the common field of view (inCommonView), -|g_i|
/// elsewhere: on the branch behind the apex g_i is positive too, so its sign alone would call
/// a target behind the rig seen. The minimum over targets is the FOV barrier's margin.
double signedFovConstraint(const StereoRig& rig, const Pose2& pose, const Vec2& x_i);
/// The same with pose.R_CtoG() given (R_CtoG): one rotation for every target at one pose.
double signedFovConstraint(const StereoRig& rig, const Pose2& pose, const Mat2& R_CtoG,
                           const Vec2& x_i);

/// The next best view to realize and the targets that must stay in view.
struct ViewGoal {
  Vec2 p_nbv = Vec2::Zero();  ///< p_o, the desired relative position of target o (eq. 9)
  Vec2 x_o = Vec2::Zero();    ///< x_hat_o, the estimated global position of target o
  std::vector<Vec2> targets;  ///< x_hat_i of every target, for the barrier
};

/// Eq. (13) with its gradients:
///   psi_hat(r, R) = psi(r, R) + rho sum_i 1 / g_i(r, R),  psi = ||R p_o - x_o + r||^2 (eq. 11).
/// grad_r (eq. 19a, positive gradient): 2 (R p_o - x_o + r) - rho sum_i grad_r g_i / g_i^2.
/// negGrad_R (eq. 19b, skew, negative gradient):
///   p_o (r - x_o)^T R - R^T (r - x_o) p_o^T  (eq. 15)  - rho sum_i negGrad_R g_i / g_i^2.
/// With R = rotationCtoG(theta), d psi_hat / d theta = -2 [negGrad_R]_(1,0).
/// min_g (optional) receives min_i g_i. The barrier is +infinity where some g_i <= 0.
double viewPotential(const StereoRig& rig, const ViewGoal& goal, double rho, const Vec2& r,
                     const Mat2& R, Vec2* grad_r = nullptr, Mat2* negGrad_R = nullptr,
                     double* min_g = nullptr);

/// Integration of the gradient flow (eq. 14) between two observations.
struct FlowOptions {
  double rho = 1e-5;           ///< barrier weight (the paper's value)
  double max_travel_m = 1e-4;  ///< the camera moves at most this far (the paper's 0.1 mm)
  double dt = 0.25;            ///< nominal Euler time step of the flow
  int max_substeps = 8;        ///< flow steps per observation at the most
  double realized_m = 1e-7;    ///< the view counts as realized once |R p_o - x_o + r| is below
  bool isValid(std::string* why = nullptr) const;
};

struct FlowResult {
  Pose2 pose;             ///< pose at the end of the flow
  double travel_m = 0.0;  ///< distance the camera moved, <= max_travel_m
  int substeps = 0;
  double min_g = 0.0;     ///< min_i g_i at the final pose
  bool realized = false;  ///< the next best view was reached
};

/// Eq. (14): r' = -grad_r psi_hat, R' = R negGrad_R psi_hat, integrated with explicit Euler steps
/// on (r, theta): since R negGrad_R = R [[0,-w],[w,0]] moves R along SO(2) as theta' = w, the
/// heading is integrated and R rebuilt from it, so R stays exactly a rotation. A step is shortened
/// so that the travel never exceeds max_travel_m, and halved when it would leave the barrier's
/// domain (some g_i <= 0), so every target stays in view.
FlowResult flowToView(const StereoRig& rig, const ViewGoal& goal, const Pose2& start,
                      const FlowOptions& options);

}  // namespace nbv
