#include "nbv/sim/world.hpp"

#include <cmath>
#include <sstream>
#include <vector>

namespace nbv {
namespace {

constexpr double kDegToRad = kPi / 180.0;

/// A seed of its own for each use of a scene's draw (SplitMix64's finalizer on a combination).
std::uint64_t mixSeed(std::uint64_t a, std::uint64_t b) {
  return SplitMix64(a ^ (b * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull)).next();
}

/// sd * N(0, 1), drawn only when sd > 0: a source with zero deviation draws nothing.
double draw(SplitMix64& rng, double sd) {
  return sd > 0.0 ? sd * rng.normal() : 0.0;
}

}  // namespace

World World::ideal() {
  return World{};
}

World World::realistic() {
  World w;
  w.name = "realistic";
  w.seed = 1;
  CalibrationErrors& c = w.calibration;
  c.baseline_rel_sd = 0.001;
  c.focal_rel_sd = 0.001;
  c.principal_point_sd_px = 0.3;
  c.vertical_misalignment_sd_px = 0.1;
  c.horizontal_misalignment_sd_px = 0.1;
  c.residual_distortion_sd_px = 0.2;
  OdometryErrors& o = w.odometry;
  o.translation_rel_sd = 0.01;
  o.heading_sd_deg_per_m = 0.5;
  o.turn_rel_sd = 0.01;
  o.scale_drift_sd = 0.01;
  o.heading_drift_sd_deg_per_m = 0.5;
  SensorModel& s = w.sensor;
  s.exposure_gain = 1.0;
  s.shot_noise_dn2_per_dn = 0.0215;
  s.read_noise_sd_dn = 0.32;
  s.defocus_sigma_px = 0.6;
  return w;
}

std::optional<World> World::preset(const std::string& name) {
  if (name == "ideal") return ideal();
  if (name == "realistic") return realistic();
  return std::nullopt;
}

std::vector<std::string> World::presetNames() {
  return {"ideal", "realistic"};
}

bool World::calibrationIdeal() const {
  const CalibrationErrors& c = calibration;
  return c.baseline_rel_sd == 0 && c.focal_rel_sd == 0 && c.principal_point_sd_px == 0 &&
         c.vertical_misalignment_sd_px == 0 && c.horizontal_misalignment_sd_px == 0 &&
         c.residual_distortion_sd_px == 0;
}

bool World::odometryIdeal() const {
  const OdometryErrors& o = odometry;
  return o.translation_rel_sd == 0 && o.heading_sd_deg_per_m == 0 && o.turn_rel_sd == 0 &&
         o.scale_drift_sd == 0 && o.heading_drift_sd_deg_per_m == 0;
}

bool World::sensorIdeal() const {
  const SensorModel& s = sensor;
  return s.exposure_gain == 1 && s.shot_noise_dn2_per_dn == 0 && s.read_noise_sd_dn == 0 &&
         s.defocus_sigma_px == 0;
}

bool World::isValid(std::string* why) const {
  const std::pair<const char*, double> sds[] = {
      {"calibration.baseline_rel_sd", calibration.baseline_rel_sd},
      {"calibration.focal_rel_sd", calibration.focal_rel_sd},
      {"calibration.principal_point_sd_px", calibration.principal_point_sd_px},
      {"calibration.vertical_misalignment_sd_px", calibration.vertical_misalignment_sd_px},
      {"calibration.horizontal_misalignment_sd_px", calibration.horizontal_misalignment_sd_px},
      {"calibration.residual_distortion_sd_px", calibration.residual_distortion_sd_px},
      {"odometry.translation_rel_sd", odometry.translation_rel_sd},
      {"odometry.heading_sd_deg_per_m", odometry.heading_sd_deg_per_m},
      {"odometry.turn_rel_sd", odometry.turn_rel_sd},
      {"odometry.scale_drift_sd", odometry.scale_drift_sd},
      {"odometry.heading_drift_sd_deg_per_m", odometry.heading_drift_sd_deg_per_m},
      {"sensor.shot_noise_dn2_per_dn", sensor.shot_noise_dn2_per_dn},
      {"sensor.read_noise_sd_dn", sensor.read_noise_sd_dn},
      {"sensor.defocus_sigma_px", sensor.defocus_sigma_px}};
  std::ostringstream msg;
  for (const auto& [key, v] : sds)
    if (!(std::isfinite(v) && v >= 0.0)) {
      msg << key << " must be a finite number >= 0, got " << v;
      break;
    }
  // Limits that keep a world physical and the image model's windows small.
  if (msg.str().empty()) {
    if (calibration.baseline_rel_sd > 0.1 || calibration.focal_rel_sd > 0.1)
      msg << "calibration: a relative standard deviation above 0.1 (10 %) is no calibration";
    else if (calibration.residual_distortion_sd_px > 5.0)
      msg << "calibration.residual_distortion_sd_px must be at most 5 px, got "
          << calibration.residual_distortion_sd_px;
    else if (sensor.defocus_sigma_px > 5.0)
      msg << "sensor.defocus_sigma_px must be at most 5 px, got " << sensor.defocus_sigma_px;
    else if (!(std::isfinite(sensor.exposure_gain) && sensor.exposure_gain > 0.0 &&
               sensor.exposure_gain <= 16.0))
      msg << "sensor.exposure_gain must be in (0, 16], got " << sensor.exposure_gain;
    else if (odometry.translation_rel_sd > 1.0 || odometry.scale_drift_sd > 1.0 ||
             odometry.turn_rel_sd > 1.0)
      msg << "odometry: a relative standard deviation above 1 (100 %) is no odometry";
  }
  if (msg.str().empty()) return true;
  if (why) *why = msg.str();
  return false;
}

SharedErrors sharedErrorsOf(const World& world) {
  SharedErrors s;
  const CalibrationErrors& c = world.calibration;
  s.calibration.baseline_rel = c.baseline_rel_sd;
  s.calibration.focal_rel = c.focal_rel_sd;
  s.calibration.principal_point_px = c.principal_point_sd_px;
  s.calibration.vertical_misalignment_px = c.vertical_misalignment_sd_px;
  s.calibration.horizontal_misalignment_px = c.horizontal_misalignment_sd_px;
  s.calibration.residual_distortion_px = c.residual_distortion_sd_px;
  s.odometry.scale_drift = world.odometry.scale_drift_sd;
  s.odometry.heading_drift_deg_per_m = world.odometry.heading_drift_sd_deg_per_m;
  return s;
}

double cornerDisplacementPx(const StereoRig& rig, double k1) {
  const double rx = std::max(rig.cx, rig.image_width - rig.cx) / rig.focal_px;
  const double ry = std::max(rig.cy, rig.image_height - rig.cy) / rig.focal_px;
  const double r = std::hypot(rx, ry);
  return k1 * rig.focal_px * r * r * r;
}

WorldRealization realizeWorld(const World& world, const StereoRig& believed,
                              std::uint64_t scene_seed) {
  WorldRealization out;
  out.believed = believed;
  out.truth = believed;
  const std::uint64_t base = mixSeed(world.seed, scene_seed);
  out.odometry_seed = mixSeed(base, 2);
  out.noise_seed = mixSeed(base, 3);
  // Calibration draws in a fixed order from their own stream.
  SplitMix64 rc(mixSeed(base, 1));
  const CalibrationErrors& c = world.calibration;
  RigErrors& e = out.rig;
  e.baseline_rel = draw(rc, c.baseline_rel_sd);
  e.focal_rel = draw(rc, c.focal_rel_sd);
  e.principal_point_px.x() = draw(rc, c.principal_point_sd_px);
  e.principal_point_px.y() = draw(rc, c.principal_point_sd_px);
  StereoRig& t = out.truth;
  t.baseline_m = believed.baseline_m * (1.0 + e.baseline_rel);
  t.focal_px = believed.focal_px * (1.0 + e.focal_rel);
  t.cx = believed.cx + e.principal_point_px.x();
  t.cy = believed.cy + e.principal_point_px.y();
  e.right_pitch_rad = draw(rc, c.vertical_misalignment_sd_px) / t.focal_px;
  e.right_yaw_rad = draw(rc, c.horizontal_misalignment_sd_px) / t.focal_px;
  const double corner = cornerDisplacementPx(t, 1.0);  // px per unit k1
  e.k1 = draw(rc, c.residual_distortion_sd_px) / corner;
  SplitMix64 ro(mixSeed(base, 4));
  out.scale_drift = draw(ro, world.odometry.scale_drift_sd);
  out.heading_drift_rad_per_m = draw(ro, world.odometry.heading_drift_sd_deg_per_m) * kDegToRad;
  return out;
}

OdometryExecutor::OdometryExecutor(const OdometryErrors& errors, const WorldRealization& r)
    : e_(errors), scale_(r.scale_drift), drift_(r.heading_drift_rad_per_m), rng_(r.odometry_seed) {}

Pose2 OdometryExecutor::execute(const Pose2& true_from, const Pose2& odom_from,
                                const Pose2& odom_to) {
  const Vec2 p = odom_from.toCamera(odom_to.r);
  const double turn = wrapAngle(odom_to.theta - odom_from.theta);
  const double d = p.norm();
  // Four draws every step, whatever the deviations: the stream stays aligned with the steps.
  const double ex = rng_.normal(), ez = rng_.normal(), eh = rng_.normal(), er = rng_.normal();
  Vec2 executed = (1.0 + scale_) * p;
  if (d > 0.0) {
    const Vec2 along = p / d, across(along.y(), -along.x());
    executed += d * e_.translation_rel_sd * (ez * along + ex * across);
  }
  const double dtheta = turn + d * (drift_ + eh * e_.heading_sd_deg_per_m * kDegToRad) +
                        std::abs(turn) * er * e_.turn_rel_sd;
  Pose2 out;
  out.r = true_from.toGlobal(executed);
  out.theta = wrapAngle(true_from.theta + dtheta);
  return out;
}

namespace {
std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// The standard normal quantile (Acklam's rational approximation, relative error < 1.2e-9).
double normalQuantile(double p) {
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  const double lo = 0.02425;
  if (p < lo) {
    const double q = std::sqrt(-2 * std::log(p));
    return (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
           ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  }
  if (p > 1 - lo) return -normalQuantile(1 - p);
  const double q = p - 0.5, r = q * q;
  return (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
         (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
}

/// The quantiles at (i + 0.5) / 65536, scaled so that the table's variance is exactly 1.
const std::vector<float>& normalTable() {
  static const std::vector<float> table = [] {
    std::vector<double> q(65536);
    double sum2 = 0;
    for (int i = 0; i < 65536; ++i) {
      q[i] = normalQuantile((i + 0.5) / 65536.0);
      sum2 += q[i] * q[i];
    }
    const double scale = 1.0 / std::sqrt(sum2 / 65536.0);
    std::vector<float> t(65536);
    for (int i = 0; i < 65536; ++i) t[i] = static_cast<float>(q[i] * scale);
    return t;
  }();
  return table;
}
}  // namespace

std::uint64_t noiseRowKey(std::uint64_t seed, std::uint64_t frame, int eye, int y) {
  std::uint64_t h = mix64(seed ^ 0xD6E8FEB86659FD93ull);
  h = mix64(h + frame * 0x9E3779B97F4A7C15ull);
  h = mix64(h + static_cast<std::uint64_t>(eye) * 0xC2B2AE3D27D4EB4Full);
  return mix64(h + static_cast<std::uint64_t>(static_cast<std::uint32_t>(y)));
}

std::uint64_t pixelHash(std::uint64_t row_key, int x) {
  return mix64(row_key +
               static_cast<std::uint64_t>(static_cast<std::uint32_t>(x)) * 0x9E3779B97F4A7C15ull);
}

const float* normalQuantiles() {
  return normalTable().data();
}

float hashNormal(std::uint64_t h) {
  return normalTable()[h >> 48];
}

float pixelNormal(std::uint64_t row_key, int x) {
  const std::uint64_t h = pixelHash(row_key, x >> 2);
  return normalTable()[(h >> (16 * (x & 3))) & 0xFFFF];
}

}  // namespace nbv
