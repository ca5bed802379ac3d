// A model of the AprilTag detector's error on the continuous centre columns, and the estimation of
// its constants from residual series (detected minus projected truth). Pure math: Eigen only.
//
// The model. Target i seen at frame k by eye e in {L, R} at continuous column
//
//   u_{e,k} = pi_e(x_i; pose_k) + mu_e + beta_i + c_{e,k} + w_{e,k}                          (N1)
//
//   pi_e      the projection of eq. (1) inverted: pi_L = f (p_x + b/2) / p_z + cx,
//             pi_R = f (p_x - b/2) / p_z + cx, p = R(theta)^T (x_i - r) (camera frame);
//   mu_e      a known systematic offset of the eye (the mean error over all tags), pixels;
//   beta_i    a bias of target i shared by both eyes, constant over frames, beta_i ~ N(0, s_b^2):
//             it does not average out (it shifts the bearing of the target, not its depth);
//   c_{e,k}   frame-to-frame correlated noise, AR(1) per eye, stationary variance s_c,e^2:
//               c_{e,k} = phi_e^g c_{e,k-g} + eta,  eta ~ N(0, s_c,e^2 (1 - phi_e^(2 g)))     (N2)
//             for a gap of g frames since the target's previous observation;
//   w_{e,k}   white noise, w ~ N(0, s_w,e^2), independent of everything else.
//
// Implied statistics of one eye's residual r = u - pi (what the detector-noise study reports):
//   mean       mu_e;
//   variance   s_b^2 + s_c,e^2 + s_w,e^2 (over targets and frames);
//   lag-j autocovariance within a target's series, after removing that series' mean:
//              gamma_j = phi_e^j s_c,e^2 (j >= 1),  gamma_0 = s_c,e^2 + s_w,e^2            (N3)
//   so the frame-to-frame correlation is rho_1 = phi_e s_c,e^2 / (s_c,e^2 + s_w,e^2).
//
// Fitting (fitDetectorNoise): mu_e is the pooled mean; gamma_0..2 are pooled over the series after
// removing each series' mean; then by (N3)  phi = gamma_2 / gamma_1,  s_c^2 = gamma_1 / phi,
// s_w^2 = gamma_0 - s_c^2 (each clamped to its valid range). The shared bias of series s is
// beta_s = (m_L,s + m_R,s) / 2 - (mu_L + mu_R) / 2 from its per-eye means m_e,s, and
//   s_b^2 = mean_s(beta_s^2) - mean_s(v_s),
//   v_s = 1/4 sum_e [s_c,e^2 (1 + phi_e) / (1 - phi_e) + s_w,e^2] / n_s                   (N4)
// the part of beta_s^2 the AR(1) and white noise leave in a mean of n_s samples.
#pragma once

#include <array>
#include <random>
#include <string>
#include <vector>

namespace nbv {

/// The constants of one eye in (N1)-(N2). Pixels.
struct EyeNoise {
  double mean_px = 0.0;         ///< mu_e: systematic offset, subtracted by the subpixel fusion
  double sigma_ar_px = 0.0;     ///< s_c,e: stationary sd of the AR(1) part
  double phi = 0.0;             ///< phi_e: AR(1) coefficient per frame, in [0, 1)
  double sigma_white_px = 0.0;  ///< s_w,e: sd of the white part

  /// sqrt(s_c^2 + s_w^2): the sd of the time-varying part.
  double sigmaVarying() const;
  /// Lag-1 correlation of the time-varying part: phi s_c^2 / (s_c^2 + s_w^2) (0 when both are 0).
  double lag1Correlation() const;
};

/// The detector noise model (N1)-(N2). The defaults were measured by `nbv detector-noise` on
/// data/scenes/default.yaml (see the README).
struct DetectorNoise {
  EyeNoise left{-0.047, 0.055, 0.95, 0.030};
  EyeNoise right{-0.047, 0.055, 0.95, 0.030};
  double sigma_bias_px = 0.04;  ///< s_b: sd of the bias beta_i shared by both eyes

  /// The model with only white noise of sd sigma per eye (no offset, bias or correlation).
  static DetectorNoise white(double sigma_px);
  const EyeNoise& eye(int e) const { return e == 0 ? left : right; }
  EyeNoise& eye(int e) { return e == 0 ? left : right; }
  /// Total sd of one eye's residual about mu_e: sqrt(s_b^2 + s_c^2 + s_w^2).
  double sigmaTotal(int e) const;
  /// Every value finite, sds >= 0, phi in [0, 1), and some noise in each eye (s_c + s_w > 0).
  /// Otherwise false with *why naming the value.
  bool isValid(std::string* why = nullptr) const;
};

/// Draws the noise mu_e + beta + c_{e,k} + w_{e,k} of (N1) for one target over n consecutive
/// frames (beta drawn once, c started from its stationary distribution). [k][e], e = 0 left.
std::vector<std::array<double, 2>> sampleNoiseSeries(const DetectorNoise& model, int n,
                                                     std::mt19937_64& rng);

/// One target's residuals r_e = u_e - pi_e over consecutive frames, both eyes (same length).
struct ResidualSeries {
  std::vector<double> left, right;
  std::size_t size() const { return left.size(); }
};

/// Plain statistics of a set of residuals of one eye.
struct EyeResidualStats {
  std::size_t samples = 0;
  double mean_px = 0.0;  ///< pooled mean (bias against the projected truth)
  double sd_px = 0.0;    ///< pooled sd about that mean
  /// Lag-1 correlation within series of length >= 2 after removing each series' mean (NaN when
  /// there are no such pairs).
  double lag1_correlation = 0.0;
};

/// Statistics of both eyes, plus the correlation between the eyes' time-varying parts and the
/// per-series shared biases beta_s.
struct ResidualStats {
  EyeResidualStats left, right;
  double eye_correlation = 0.0;        ///< corr(d_L, d_R) of the series-mean-removed residuals
  std::vector<double> series_bias_px;  ///< beta_s + (mu_L + mu_R) / 2, per series (n >= 2)
};
ResidualStats residualStats(const std::vector<ResidualSeries>& series);

/// Fits (N1)-(N2) by (N3)-(N4). Series of length 1 (independent samples, e.g. random poses) count
/// for mu only; the correlation needs series of length >= 3 and the bias series of length
/// >= min_bias_length. False with *why when there are too few samples (fewer than 2 series of
/// length >= 3) or a residual is not finite. A floor `min_white_px` keeps s_w > 0.
bool fitDetectorNoise(const std::vector<ResidualSeries>& series, DetectorNoise* model,
                      std::string* why, int min_bias_length = 20, double min_white_px = 0.005);

}  // namespace nbv
