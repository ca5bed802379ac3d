// The world a loop runs in (issue 29, lib/doc/world.md): the error sources a real robot meets
// that the paper's world leaves out. Calibration: the rig that renders (the true rig) differs from
// the rig the estimator reads (the believed rig). Odometry: the commanded motion is executed with
// noise and drift; the estimator and the planner see only the odometry. Sensor: optics and sensor
// noise between the rendered radiance and the 8-bit image the detector reads. Plain data, Eigen
// only; the presets `ideal` (today's world, every output byte-identical) and `realistic`.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "nbv/geometry/pose2.hpp"
#include "nbv/sim/split_mix64.hpp"
#include "nbv/stereo/shared_errors.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Standard deviations of the calibration's errors: the true rig is drawn around the believed one
/// once per scene. All zero: the rig renders as it is believed.
struct CalibrationErrors {
  double baseline_rel_sd = 0;        ///< b_true = b (1 + e), e ~ N(0, sd^2)
  double focal_rel_sd = 0;           ///< f_true = f (1 + e) (both eyes)
  double principal_point_sd_px = 0;  ///< (cx, cy)_true = (cx, cy) + N(0, sd^2) per axis (both eyes)
  /// The right eye's rotation about the baseline (camera x), as the rows it shifts that eye's
  /// image by: pitch = N(0, sd^2) / f_true; the vertical disparity rectification leaves.
  double vertical_misalignment_sd_px = 0;
  /// The right eye's rotation about the vertical (camera y), as the columns it shifts that eye's
  /// image by: yaw = N(0, sd^2) / f_true; a disparity bias.
  double horizontal_misalignment_sd_px = 0;
  /// Residual radial distortion (both eyes), as the radial displacement at the image corner:
  /// k1 = N(0, sd^2) / (f r_c^3), r_c the corner's normalized radius.
  double residual_distortion_sd_px = 0;
};

/// The odometry's errors: each commanded motion (distance d, turn dtheta in the body frame) is
/// executed with white noise per step and a drift drawn once per scene.
struct OdometryErrors {
  double translation_rel_sd = 0;    ///< along and across the motion: N(0, (sd d)^2) each
  double heading_sd_deg_per_m = 0;  ///< heading: N(0, (sd d)^2), sd in degrees per metre
  double turn_rel_sd = 0;           ///< heading: N(0, (sd dtheta)^2)
  double scale_drift_sd = 0;        ///< per scene: the executed translation is (1 + s) times it
  double heading_drift_sd_deg_per_m = 0;  ///< per scene: a heading bias rate, degrees per metre
};

/// The sensor between the rendered image and the detector: I = q(g (k * W(R)) + n), R the render,
/// W the residual distortion, k a Gaussian defocus of defocus_sigma_px, g the exposure gain, n
/// Gaussian of variance shot * g (k * W(R)) + read^2 (DN), q rounding to 8 bits with clipping.
struct SensorModel {
  double exposure_gain = 1;          ///< g
  double shot_noise_dn2_per_dn = 0;  ///< shot noise variance per DN of signal (DN^2 / DN)
  double read_noise_sd_dn = 0;       ///< read noise, DN
  double defocus_sigma_px = 0;       ///< Gaussian blur added to the render's own, px
};

/// A world: its name, its seed and its error sources.
struct World {
  std::string name = "ideal";
  std::uint64_t seed = 0;
  CalibrationErrors calibration;
  OdometryErrors odometry;
  SensorModel sensor;

  /// Today's world and the paper's: no error source at all.
  static World ideal();
  /// The levels of real calibrations and robots (lib/doc/world.md: the values and their sources).
  static World realistic();
  /// The preset of this name ("ideal", "realistic"); std::nullopt otherwise.
  static std::optional<World> preset(const std::string& name);
  static std::vector<std::string> presetNames();

  bool calibrationIdeal() const;
  bool odometryIdeal() const;
  bool sensorIdeal() const;
  /// No error source: the loop takes today's code path (no draw, no image copy).
  bool isIdeal() const { return calibrationIdeal() && odometryIdeal() && sensorIdeal(); }
  /// Every standard deviation finite and >= 0, the gain finite and > 0; otherwise false with *why
  /// naming the key as the world file spells it ("calibration.baseline_rel_sd must be ...").
  bool isValid(std::string* why = nullptr) const;
};

/// What an estimator in `world` considers (stereo/shared_errors.hpp): its calibration deviations
/// and its odometry's drift deviations, as stated (the per-step odometry noise is not a shared
/// error). None for a world without calibration and odometry errors.
SharedErrors sharedErrorsOf(const World& world);

/// The rig's errors one scene draws.
struct RigErrors {
  double baseline_rel = 0, focal_rel = 0;
  Vec2 principal_point_px = Vec2::Zero();
  double right_pitch_rad = 0;  ///< about the baseline: positive moves the right image down
  double right_yaw_rad = 0;    ///< about the vertical: positive moves the right image right
  double k1 = 0;  ///< the image at u shows the render at c + (u - c)(1 + k1 r^2), r = |u - c| / f
};

/// One scene's draw of a world: the true rig beside the believed one, the odometry's drift, and
/// the seeds of the per-step odometry noise and of the per-pixel sensor noise.
struct WorldRealization {
  StereoRig believed, truth;
  RigErrors rig;
  double scale_drift = 0;              ///< s
  double heading_drift_rad_per_m = 0;  ///< the heading bias rate
  std::uint64_t odometry_seed = 0, noise_seed = 0;
};

/// The draw of `world` for the scene of seed `scene_seed` around the believed rig: deterministic
/// in (world.seed, scene_seed); the draws of a source with zero deviations are exactly zero.
WorldRealization realizeWorld(const World& world, const StereoRig& believed,
                              std::uint64_t scene_seed);

/// The radial displacement of the image corner, px, of a distortion k1 on `rig`.
double cornerDisplacementPx(const StereoRig& rig, double k1);

/// The commanded motion executed with the odometry's errors, step by step (one stream of draws
/// per scene, four normals per step).
class OdometryExecutor {
 public:
  OdometryExecutor(const OdometryErrors& errors, const WorldRealization& realization);
  /// The true pose after commanding the motion odom_from -> odom_to (in odom_from's body frame:
  /// translation p = odom_from.toCamera(odom_to.r), turn dtheta) from true_from:
  ///   p' = (1 + s) p + d (e_x, e_z) sd_t,  dtheta' = dtheta + d (h + e_h sd_h) + |dtheta| e_r sd_r
  /// with d = |p|, e ~ N(0, 1), h the heading drift rate.
  Pose2 execute(const Pose2& true_from, const Pose2& odom_from, const Pose2& odom_to);

 private:
  OdometryErrors e_;
  double scale_ = 0, drift_ = 0;
  SplitMix64 rng_;
};

/// The sensor noise, counter-based: a key per (seed, frame, eye, image row), a 64-bit hash per
/// group of four pixels of that row (x / 4) and, for pixel x, the normal quantile of its 16 bits
/// (x % 4) of that hash. The same whatever order or subset of pixels asks, so the windowed loop
/// sees a whole render's noise.
std::uint64_t noiseRowKey(std::uint64_t seed, std::uint64_t frame, int eye, int y);
/// The hash of group g (pixels 4 g .. 4 g + 3) of a row.
std::uint64_t pixelHash(std::uint64_t row_key, int g);
/// 65536 equally likely values of a standard normal: the quantiles at (i + 0.5) / 65536,
/// rescaled to unit variance (tails at 4.3 sigma).
const float* normalQuantiles();
/// The standard normal number of the top 16 bits of a hash.
float hashNormal(std::uint64_t h);
/// The noise of pixel x of a row: normalQuantiles()[bits 16 (x % 4) .. of pixelHash(key, x / 4)].
float pixelNormal(std::uint64_t row_key, int x);

}  // namespace nbv
