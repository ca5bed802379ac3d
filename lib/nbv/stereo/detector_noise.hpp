// A model of the AprilTag detector's error on the continuous centre columns, and the estimation of
// its constants from residual series (detected minus projected truth). Pure math: Eigen only.
//
// The model. Target i seen at its k-th observation by eye e in {L, R} at continuous column
//
//   u_{e,k} = pi_e(x_i; pose_k) + mu_e + beta_{i,k} + c_{e,k} + w_{e,k}                      (N1)
//
//   pi_e      the projection of eq. (1) inverted: pi_L = f (p_x + b/2) / p_z + cx,
//             pi_R = f (p_x - b/2) / p_z + cx, p = R(theta)^T (x_i - r) (camera frame);
//   mu_e      a known systematic offset of the eye (the mean error over all tags), pixels;
//   beta_i,k  an error shared by both eyes that drifts slowly (over hundreds of frames): AR(1)
//             with coefficient phi_b close to 1 and stationary variance s_b^2 (phi_b = 1: a
//             constant bias per target). It does not average out over a short run: it shifts the
//             bearing of the target (both columns alike), not its depth;
//   c_{e,k}   fast frame-to-frame correlated noise, AR(1) per eye, independent between the eyes;
//   w_{e,k}   white noise, w ~ N(0, s_w,e^2), independent of everything else.
// The clock. The detector's error is a function of the tag's image, and the same image gives the
// same error: the AR(1) parts decorrelate as the tag's image changes, not as time passes. The
// change between two observations of a target at x (camera depths z_a, z_b) is its corners'
// motion: the centre column's, plus the scale's for a tag of half size h (clock_half_size_m),
//   m = (|du_L| + |du_R|) / 2 + h f |z_b - z_a| / z_b^2   (px)                            (N6)
// and one step of the model is step_image_px of it (the mean change per frame of the study's
// paths, where the coefficients were measured per frame): g = m / step_image_px (step_image_px
// = 0: g = the number of frames, a clock of time). Over g steps the AR(1) parts evolve as
//   a_k = phi^g a_{k-g} + eta,  eta ~ N(0, s^2 (1 - phi^(2 g)))                            (N2)
// with (phi, s) = (phi_b, s_b) for beta and (phi_e, s_c,e) for c_e.
//
// Implied statistics of one eye's residual r = u - pi (what the detector-noise study reports):
//   mean       mu_e;  variance  s_b^2 + s_c,e^2 + s_w,e^2;
//   lag-j autocovariance about mu, per eye and of the common mode m = (r_L + r_R) / 2:
//     gamma_e(j) = s_b^2 phi_b^j + s_c,e^2 phi_e^j + s_w,e^2 [j = 0]                        (N3)
//     gamma_m(j) = s_b^2 phi_b^j + (s_c,L^2 phi_L^j + s_c,R^2 phi_R^j) / 4 + ... [j = 0]
//   so the frame-to-frame correlation is rho_1 = gamma_e(1) / gamma_e(0).
//
// Fitting (fitDetectorNoise) on series of consecutive frames, about the pooled means mu_e:
//   slow part from two long lags j1 < j2 of the common mode, where the fast part has died out
//   (its remainder, from the previous iterate, is subtracted; three iterations); j2 is the first
//   lag from lag_long on where G has fallen to G(j1) / 2, so that the ratio is well measured
//   however slowly the shared error drifts:
//     phi_b = (G(j2) / G(j1))^(1 / (j2 - j1)),  s_b^2 = G(j1) / phi_b^j1,
//     G(j) = gamma_m(j) - (s_c,L^2 phi_L^j + s_c,R^2 phi_R^j) / 4;                         (N4)
//   fast part per eye from g(j) = gamma_e(j) - s_b^2 phi_b^j at lags 0, 1, 2:
//     phi_e = g(2) / g(1),  s_c,e^2 = g(1) / phi_e,  s_w,e^2 = g(0) - s_c,e^2               (N5)
//   each clamped to its valid range.
#pragma once

#include <array>
#include <random>
#include <string>
#include <vector>

#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// The constants of one eye in (N1)-(N2). Pixels.
/// The physical range of the detector noise constants in pixels (|mean_px|, the standard
/// deviations, step_image_px): a detector's error is a fraction of a pixel; 10 px is generous.
constexpr double kMaxNoisePx = 10.0;

struct EyeNoise {
  double mean_px = 0.0;         ///< mu_e: systematic offset, subtracted by the subpixel fusion
  double sigma_ar_px = 0.0;     ///< s_c,e: stationary sd of the AR(1) part
  double phi = 0.0;             ///< phi_e: AR(1) coefficient per frame, in [0, 1)
  double sigma_white_px = 0.0;  ///< s_w,e: sd of the white part

  /// sqrt(s_c^2 + s_w^2): the sd of the eye's own (fast) part, without the shared drift.
  double sigmaVarying() const;
  /// Lag-1 correlation of the fast part: phi s_c^2 / (s_c^2 + s_w^2) (0 when both are 0).
  double lag1Correlation() const;
};

/// The detector noise model (N1)-(N2). The defaults are those of nbv's detector (the AprilTag
/// library, then the sub-pixel edge fit of detect/edge_fit.hpp) on renders, measured by
/// `nbv detector-noise --random-scenes 10 --first-seed 1001 --paths 2` (random layouts 1001-1010,
/// per layout 2 planned paths of 1500 frames, moving as `nbv run` moves, and 200 random poses;
/// see lib/doc/fusions.md).
struct DetectorNoise {
  EyeNoise left{0.0018, 0.0126, 0.677, 0.0050};
  EyeNoise right{0.0018, 0.0123, 0.678, 0.0050};
  double sigma_bias_px = 0.0169;  ///< s_b: stationary sd of the error beta shared by both eyes
  double phi_bias = 0.9978;       ///< phi_b: its AR(1) coefficient per step, in [0, 1]
  /// The clock of (N2), (N6): the tag's image change per step, px; 0: one step per frame.
  double step_image_px = 0.0396;
  double clock_half_size_m = 0.1;  ///< h of (N6): half the tags' size, metres

  /// The model with only white noise of sd sigma per eye (no offset, bias or correlation).
  static DetectorNoise white(double sigma_px);
  /// The same measurement with the library's own edges (no edge fit, `--no-fit-edges`): the
  /// built-in model of a detector that skips the fit, and of recorded images (replay without a
  /// noise file of its own, detect): about 4 times the fitted edges' error on renders, as real
  /// cameras add blur, noise and rectification error that renders lack (lib/doc/real-images.md).
  static DetectorNoise libraryEdges();
  const EyeNoise& eye(Eye e) const { return e == Eye::Left ? left : right; }
  EyeNoise& eye(Eye e) { return e == Eye::Left ? left : right; }
  /// Total sd of one eye's residual about mu_e: sqrt(s_b^2 + s_c^2 + s_w^2).
  double sigmaTotal(Eye e) const;
  /// gamma_e(1) / gamma_e(0) of (N3): the model's frame-to-frame correlation of eye e.
  double lag1Correlation(Eye e) const;
  /// Steps of (N2) between two observations `frames` frames and `change_px` of (N6) apart.
  double steps(double change_px, int frames) const {
    return step_image_px > 0.0 ? change_px / step_image_px : static_cast<double>(frames);
  }
  /// Every value finite, sds >= 0, phi_e in [0, 1), phi_b in [0, 1], s_w > 0 in each eye,
  /// step_image_px >= 0, clock_half_size_m >= 0.
  /// Otherwise false with *why naming the value.
  bool isValid(std::string* why = nullptr) const;
};

/// Draws the noise mu_e + beta_k + c_{e,k} + w_{e,k} of (N1) for one target over n consecutive
/// frames (beta and c started from their stationary distributions). [k][e], e = 0 left.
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

/// Statistics of both eyes, plus the correlation between the eyes and the per-series means.
struct ResidualStats {
  EyeResidualStats left, right;
  /// corr(r_L, r_R) after removing each series' mean (what is left of the shared drift within a
  /// series makes it positive).
  double eye_correlation = 0.0;
  std::vector<double> series_bias_px;  ///< (m_L + m_R) / 2 per series (n >= 2): shared bias
};
ResidualStats residualStats(const std::vector<ResidualSeries>& series);

struct NoiseFitOptions {
  int lag_short = 30;  ///< j1 of (N4), frames
  int lag_long = 90;   ///< the least j2 of (N4), frames (> j1)
  /// j2 grows from lag_long until the slow part has fallen to half its value at j1, up to this
  /// and a third of the longest series.
  int lag_longest = 600;
  double min_white_px = 0.005;  ///< floor of s_w (the fusion needs some white noise)
};

/// Fits (N1)-(N2) by (N4)-(N5). Series of length 1 (independent samples, e.g. random poses)
/// count for mu only. False with *why when a residual is not finite, the eyes' lengths differ, or
/// there is too little data: fewer than 2 series longer than j2 (the slow shared part needs
/// them). The coefficients are per frame of the series: the model's clock is left at frames
/// (step_image_px 0); the study sets it from its paths.
bool fitDetectorNoise(const std::vector<ResidualSeries>& series, DetectorNoise* model,
                      std::string* why, const NoiseFitOptions& options = {});

}  // namespace nbv
