// Errors shared by every frame and every tag of a rig (issue 29, item 2; lib/doc/fusions.md,
// "Shared errors"): the calibration's (the rig differs from the one the estimator reads) and the
// odometry's drift (the pose the estimator reads differs from the true one by an error that grows
// with the distance). Neither averages away with more frames, so the fusions do not estimate them
// but consider them (a Schmidt filter): each keeps, per target, the sensitivity S = d x_hat / d c
// of its estimate to the shared parameters c ~ N(0, Sigma_c) and reports P + S Sigma_c S^T.
//
// The shared parameters, in this order (kSharedParams):
//   c0  baseline, relative:            b_true = b (1 + c0)
//   c1  focal length, relative:        f_true = f (1 + c1)             (both eyes)
//   c2  principal point column, px:    cx_true = cx + c2               (both eyes)
//   c3  horizontal misalignment, px:   the right image shifted right by c3 (a disparity bias)
//   c4  residual radial distortion, px at the image corner (both eyes, k1 = c4 / (f r_c^3))
//   c5  odometry scale drift:          the executed translation is (1 + c5) times the command
//   c6  odometry heading drift, rad/m: the executed turn gains c6 per metre travelled
// The principal point row and the vertical misalignment move rows only: the fusions, which use
// columns, have zero sensitivity to them (the rig file still carries them).
//
// Column sensitivity H = d(u_L, u_R) / dc of a point seen at (u_L, u_R) from the odometry pose
// (x_e = u_e - cx, d = u_L - u_R, p the camera-frame point, v the row):
//   H[:,0] = (d/2, -d/2)            H[:,1] = (x_L, x_R)       H[:,2] = (1, 1)     H[:,3] = (0, 1)
//   H[:,4] = -x_e (x_e^2 + (v - cy)^2) / (f^2 D1),  D1 = f r_c^3 (the corner's shift per unit k1)
//   H[:,5..6] = [-J_u_p R^T,  J_u_p J^T p] G,   J = [[0, -1], [1, 0]],
//     J_u_p = [[f/z, -f (p_x + b/2)/z^2], [f/z, -f (p_x - b/2)/z^2]],
// with G = d(r, theta)/d(c5, c6) (3x2) the pose error's sensitivity (PoseSensitivity). The
// position-space sensitivity of a triangulation is J_c = R J_p_x H (J_p_x of eq. 1).
#pragma once

#include <Eigen/Core>
#include <string>

#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

constexpr int kSharedParams = 7;
using SharedVec = Eigen::Matrix<double, kSharedParams, 1>;
/// d(2-vector)/dc: a column sensitivity H or a position sensitivity S.
using SharedJacobian = Eigen::Matrix<double, 2, kSharedParams>;

/// Standard deviations of a calibration's errors (the fields of sim/world.hpp's
/// CalibrationErrors, as a rig file's `calibration_sd` map spells them without the `_sd`).
struct CalibrationUncertainty {
  double baseline_rel = 0;
  double focal_rel = 0;
  double principal_point_px = 0;
  double vertical_misalignment_px = 0;
  double horizontal_misalignment_px = 0;
  double residual_distortion_px = 0;
  bool isZero() const;
  /// Every value finite and >= 0 (relative ones at most 0.1, pixel ones at most 50 px);
  /// otherwise false with *why naming the key as `prefix` + the field's name.
  bool isValid(const std::string& prefix, std::string* why) const;
};

/// A calibration's fit deviations as calibration tools report them (OpenCV's calibrateCamera
/// and the spread of its per-pair poses in nbv calibrate; Kalibr's results-cam.txt): per eye the
/// focal lengths with their deviations, the principal point's and the first radial distortion
/// coefficient's; the baseline's length and its deviation; the deviations of the rotation
/// between the eyes about x (pitch) and y (yaw).
struct CalibrationFitDeviations {
  struct Eye {
    double fx = 0, fy = 0, sd_fx = 0, sd_fy = 0, sd_cx = 0, sd_cy = 0, sd_k1 = 0;
  };
  Eye eyes[2];
  double baseline_m = 0, sd_baseline_m = 0, sd_pitch_rad = 0, sd_yaw_rad = 0;
};

/// The deviations in the rectified rig's terms: conservatively the larger relative focal and
/// principal-point deviation of the two eyes (not averaged down); the distortion's as its shift
/// at the image corner (sd_k1 cornerShiftPerK1); the rotation's as px at the rectified focal
/// length; each clamped to what a rig file accepts (a fit that poor is reported, not refused).
CalibrationUncertainty calibrationUncertaintyOf(const CalibrationFitDeviations& d,
                                                const StereoRig& rectified);

/// The stated default for a rig whose file carries no uncertainty (lib/doc/fusions.md): the
/// realistic world's calibration levels, the floor for a real calibration.
CalibrationUncertainty defaultCalibrationUncertainty();

/// The drift of the odometry, per scene: the executed translation's scale error and the heading
/// error's rate (sim/world.hpp's OdometryErrors scale_drift_sd, heading_drift_sd_deg_per_m). The
/// per-step white noise is not modelled (lib/doc/fusions.md says how small it is).
struct OdometryUncertainty {
  double scale_drift = 0;
  double heading_drift_deg_per_m = 0;
  bool isZero() const { return scale_drift == 0 && heading_drift_deg_per_m == 0; }
};

/// What a session considers: the shared errors' standard deviations and the cells' widening.
struct SharedErrors {
  CalibrationUncertainty calibration;
  OdometryUncertainty odometry;
  /// The cells' widening in standard deviations of the shared column shift (CellFusion).
  double cell_sigma = 3.0;
  /// Any shared error: the fusions take the consider paths. None: today's paths exactly.
  bool active() const { return !calibration.isZero() || !odometry.isZero(); }
  /// diag(Sigma_c) in the order of the header.
  SharedVec variances() const;
};

/// G = d(r_x, r_y, theta)/d(c5, c6) of the odometry pose's error, along the path: the start is
/// exact (G = 0); each commanded motion from `from` to `to` (translation p = from.toCamera(to.r),
/// d = |p|) executed as (1 + c5) p and a turn plus c6 d from the true pose gives, linearized,
///   G_r += [R(theta) p, 0] + R(theta) J p G_theta,   G_theta += [0, d].
struct PoseSensitivity {
  Eigen::Matrix<double, 3, 2> G = Eigen::Matrix<double, 3, 2>::Zero();
  void advance(const Pose2& from, const Pose2& to);
  PoseSensitivity advanced(const Pose2& from, const Pose2& to) const {
    PoseSensitivity s = *this;
    s.advance(from, to);
    return s;
  }
};

/// H of the header for a point seen at columns (u_left, u_right), row v, at camera-frame p_cam
/// from `pose` (R_CtoG its rotation), with pose sensitivity G (nullptr: no odometry part).
SharedJacobian columnSensitivity(const StereoRig& rig, const Mat2& R_CtoG, const Vec2& p_cam,
                                 double u_left, double u_right, double v, const PoseSensitivity* G);

/// D1 = f r_c^3: the corner's radial shift, px, per unit k1 (r_c the corner's normalized radius).
double cornerShiftPerK1(const StereoRig& rig);

/// S Sigma S^T for a diagonal Sigma given by its variances.
inline Mat2 sharedCovariance(const SharedJacobian& S, const SharedVec& var) {
  return S * var.asDiagonal() * S.transpose();
}

}  // namespace nbv
