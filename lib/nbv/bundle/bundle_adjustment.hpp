// The joint estimator of the tags, the rig's poses and the rig's correction (issue 29, item 3;
// lib/doc/bundle.md): a bundle adjustment on the detected tag corners, solved with Ceres, with
// the marginal covariances of its estimates. Static tags of known size seen from a moving rig
// make the rig's scale (baseline against focal length), its principal point, the right eye's
// misalignment and the odometry's drift observable; what the tags do not make observable is held
// by the priors (the calibration's and the odometry's uncertainty), so every covariance is that
// of a well-posed problem.
//
// The model (lib/doc/bundle.md has it with its reasons). Unknowns:
//   tag t:    centre (X_t, Y_t) in the global frame; height h_t of its centre above the optical
//             centres and yaw psi_t (the direction its face looks at), each known (held) or
//             estimated; half side a_t of its black square, known or one shared unknown;
//   frame k:  the rig's pose (x_k, y_k, theta_k), the first keyframe's held (the gauge);
//   rig:      c = (kb, kf, dcx, dcy, wR, pR, k1c, e): the rig that made the images has
//             b' = b (1 + kb), f' = f (1 + kf), (cx', cy') = (cx + dcx, cy + dcy) (both eyes),
//             the right eye turned by yaw wR / f' about its vertical and pitch pR / f' about its
//             x axis (a disparity bias and a vertical disparity of about wR and pR px), and a
//             radial distortion k1 = k1c / D (D the image corner's displacement per unit k1);
//   odometry: a scale drift s and a heading drift rate hd (rad/m) of the odometry, when given.
// Corner j of tag t (sigma_j, tau_j in {-1, +1}: left/right, down/up as seen from its front):
//   P = (X_t, Y_t) + sigma_j a_t rho_t,  rho_t = (-sin psi_t, cos psi_t) (the viewer's right),
//   height y = h_t + tau_j a_t; in the rig frame (x right, z forward) p = R(theta_k)^T (P - r_k);
//   in eye e (s_e = -1 left, +1 right): (X, Y, Z) = (p_x - s_e b'/2, y, p_z), the right eye's
//   turned by its yaw then pitch (as the renderer turns it); the ideal image point
//   u_r = f' X / Z + cx', v_r = cy' - f' Y / Z, and the distorted one
//   u = c' + (u_r - c')(1 - k1 |u_r - c'|^2 / f'^2) (the image model's W to first order),
//   plus the edge bias (sigma_j e, -tau_j e).
// Residuals: (u - u_meas) / sigma_px for both coordinates of every corner of every tag in both
// eyes of every keyframe (a Huber loss at `huber` sigmas); the odometry between consecutive
// keyframes i, j, with p_o = odom_i^-1 odom_j (translation in i's body frame, length d) and
// turn dth_o:
//   (R(theta_i)^T (r_j - r_i) - (1 + s) p_o) / max(t_rel d, floor_m),
//   wrap(theta_j - theta_i - dth_o - d hd) / max(sqrt((h d)^2 + (turn_rel dth_o)^2), floor_rad);
// priors c_i / sd_i (the calibration's uncertainty), s / sd_s and hd / sd_hd.
// Keyframes: the first frame, then every frame that sees a tag no keyframe saw or whose view is
// at least keyframe_px from every keyframe's (the largest motion of a tag both see, mean over
// its corners, left eye): frames a fraction of a pixel apart, or back at a view seen before,
// carry the same detector error and would be counted as independent evidence.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/shared_errors.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// The four corners of one tag's black square in one eye, image pixels (u right, v down, nbv's
/// pixel convention), in any order: the estimator orders them by position (the tags stand
/// upright and the rig does not roll).
using TagCornerPixels = std::array<Vec2, 4>;

/// One tag seen in both eyes of a frame.
struct BundleTagObservation {
  int id = -1;
  TagCornerPixels left, right;
};

/// One frame's observations, with the pose the odometry (or poses.csv) gives and, for the
/// evaluation only, the true pose.
struct BundleFrame {
  int frame = 0;
  std::optional<Pose2> odometry;
  std::optional<Pose2> truth;
  std::vector<BundleTagObservation> tags;
};

/// What is known of a tag before any image: the half side of its black square (metres; 0:
/// unknown), its yaw and its centre's height above the optical centres, each when known.
struct BundleTagPrior {
  double half_side_m = 0;
  std::optional<double> yaw;
  std::optional<double> height_m;
};

/// The odometry's noise and drift priors between keyframes (the realistic world's levels by
/// default).
struct BundleOdometryPrior {
  double translation_rel_sd = 0.01;         ///< per unit of travel, along and across
  double heading_sd_deg_per_m = 0.5;        ///< heading noise per metre of travel
  double turn_rel_sd = 0.01;                ///< heading noise per radian turned
  double scale_drift_sd = 0.01;             ///< prior of the scale drift s
  double heading_drift_sd_deg_per_m = 0.5;  ///< prior of the heading drift rate hd
  double floor_m = 1e-5;                    ///< least translation deviation between keyframes
  double floor_rad = 1e-5;                  ///< least heading deviation between keyframes
};

struct BundleOptions {
  StereoRig rig;  ///< the believed (rectified) rig
  /// The calibration's uncertainty: the rig correction's prior (nbv/stereo/shared_errors.hpp; a
  /// rig file's `calibration_sd`, default the stated one: the levels of real calibrations). A
  /// zero holds that component at zero.
  CalibrationUncertainty calibration = defaultCalibrationUncertainty();
  BundleOdometryPrior odometry;
  std::map<int, BundleTagPrior> tags;  ///< per tag id; ids without an entry: default_tag
  BundleTagPrior default_tag;
  /// The detector's corner noise, px (each coordinate): 0.05, 2.8 times the RMS residual on
  /// renders (0.018 px), for the errors keyframes apart still share (chosen on the default
  /// scene's realistic draws, lib/doc/bundle.md).
  double corner_sigma_px = 0.05;
  /// Prior deviation of the detector's edge bias e, px: every detected corner of a black square
  /// is taken as found e px outside the square along both image axes (blur and thresholding
  /// shift the square's edges; a 0.01 px bias on an 80 px tag is a 0.025% error of scale).
  double edge_bias_sd_px = 0.1;
  /// How far a view must be from every keyframe's to be a new keyframe, px: 2 (at 0.5 px the
  /// keyframes of a next-best-view path share their detector errors and the covariance comes out
  /// too small, lib/doc/bundle.md).
  double keyframe_px = 2.0;
  double huber = 3.0;  ///< Huber loss threshold, in sigmas (0: plain least squares)
  int max_iterations = 100;
  int threads = 1;
  /// The covariances scaled by the reprojection residuals' variance factor when it is above 1
  /// (the detector noisier than corner_sigma_px says).
  bool scale_by_variance_factor = true;
  /// The first keyframe's pose when no frame has odometry (the gauge): the origin by default.
  Pose2 start;
  bool isValid(std::string* why) const;
};

/// The rig correction c of the model above and its covariance (order as in values()), with the
/// detector's edge bias (not the rig's, but as shared by every frame and tag).
struct RigCorrection {
  double baseline_rel = 0, focal_rel = 0, cx_px = 0, cy_px = 0;
  double right_yaw_px = 0, right_pitch_px = 0, distortion_px = 0, edge_bias_px = 0;
  Eigen::Matrix<double, 8, 8> covariance = Eigen::Matrix<double, 8, 8>::Zero();
  std::array<double, 8> values() const {
    return {baseline_rel, focal_rel,      cx_px,         cy_px,
            right_yaw_px, right_pitch_px, distortion_px, edge_bias_px};
  }
  static std::array<const char*, 8> names();
  /// The believed rig with the correction's baseline, focal length and principal point.
  StereoRig apply(const StereoRig& rig) const;
};

struct BundleTag {
  int id = -1;
  Vec2 position = Vec2::Zero();  ///< centre, global frame
  Mat2 covariance = Mat2::Zero();
  double yaw = 0, height_m = 0, half_side_m = 0;
  bool yaw_estimated = false, height_estimated = false;
  int observations = 0;  ///< keyframes that saw it
};

struct BundlePose {
  int frame = 0;
  Pose2 pose;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< (x, y, theta)
  bool held = false;                                     ///< the gauge
  std::optional<Pose2> odometry, truth;
};

struct BundleResult {
  std::vector<BundleTag> tags;         ///< sorted by id
  std::vector<BundlePose> trajectory;  ///< the keyframes
  RigCorrection rig;
  bool odometry_used = false;
  double scale_drift = 0, heading_drift_rad_per_m = 0;
  Mat2 drift_covariance = Mat2::Zero();
  bool half_side_estimated = false;
  double half_side_m = 0, half_side_sd_m = 0;  ///< the shared half side, when estimated
  int frames = 0, keyframes = 0, corner_residuals = 0, iterations = 0;
  double initial_rms_px = 0, final_rms_px = 0;  ///< reprojection RMS, px
  double variance_factor = 1;  ///< sum of squared normalized reprojection residuals / dof
  double covariance_scale = 1;
  bool converged = false;
  double solve_s = 0, covariance_s = 0;
  std::string termination;  ///< Ceres' message
};

struct BundleProgress {
  std::string stage;  ///< "initialize", "solve", "covariance"
  int iteration = 0;
  double cost = 0;
};

/// Estimates tags, keyframe poses and rig correction from `frames` (in frame order). False with
/// *why when there is nothing to estimate (no frame sees a tag), the options are invalid or the
/// covariance cannot be computed.
bool bundleAdjust(const std::vector<BundleFrame>& frames, const BundleOptions& options,
                  BundleResult* result,
                  const std::function<void(const BundleProgress&)>& progress = nullptr,
                  std::string* why = nullptr);

/// The model's corner j (0 top left, 1 top right, 2 bottom right, 3 bottom left, as seen from the
/// tag's front) of a tag of centre `centre`, height h, yaw psi and half side a, seen by `eye` of
/// `rig` corrected by `c` from `pose`: the image point (u, v) of the model above. Exposed for the
/// tests and for synthetic corners; false when the corner is not in front of the eye.
bool projectTagCorner(const StereoRig& rig, const RigCorrection& c, const Pose2& pose,
                      const Vec2& centre, double height_m, double yaw, double half_side_m,
                      int corner, Eye eye, Vec2* uv);

/// Orders four detected corners as projectTagCorner numbers them: the two with the smaller v are
/// the top ones, each pair ordered by u.
TagCornerPixels orderCorners(const TagCornerPixels& corners);

}  // namespace nbv
