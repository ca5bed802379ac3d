// The world's error sources (nbv/sim/world.hpp, lib/doc/world.md): presets, validation, the draw
// of a scene (deterministic, at the stated deviations, nothing drawn for a source at zero), the
// odometry's execution over a path, and the sensor noise's hash.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nbv/sim/world.hpp"

using namespace nbv;

namespace {

struct Stats {
  double mean = 0, sd = 0;
};
Stats stats(const std::vector<double>& v) {
  Stats s;
  for (double x : v) s.mean += x;
  s.mean /= static_cast<double>(v.size());
  for (double x : v) s.sd += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(s.sd / static_cast<double>(v.size() - 1));
  return s;
}

/// The sample sd of n normal draws is within 4 of its standard errors (sd / sqrt(2 n)).
void expectSd(const std::vector<double>& v, double sd, const char* what) {
  const Stats s = stats(v);
  const double se = sd / std::sqrt(2.0 * static_cast<double>(v.size()));
  EXPECT_NEAR(s.sd, sd, 4 * se) << what;
  EXPECT_NEAR(s.mean, 0.0, 4 * sd / std::sqrt(static_cast<double>(v.size()))) << what;
}

}  // namespace

TEST(World, PresetsAndTheirLevels) {
  EXPECT_TRUE(World::ideal().isIdeal());
  EXPECT_TRUE(World::ideal().isValid());
  EXPECT_TRUE(World{}.isIdeal());
  const World r = World::realistic();
  std::string why;
  EXPECT_TRUE(r.isValid(&why)) << why;
  EXPECT_FALSE(r.isIdeal());
  EXPECT_FALSE(r.calibrationIdeal());
  EXPECT_FALSE(r.odometryIdeal());
  EXPECT_FALSE(r.sensorIdeal());
  // The floor for a realistic world.
  EXPECT_GE(r.calibration.baseline_rel_sd, 0.001);
  EXPECT_GE(r.calibration.focal_rel_sd, 0.001);
  EXPECT_GE(r.calibration.principal_point_sd_px, 0.3);
  EXPECT_GE(r.calibration.vertical_misalignment_sd_px, 0.1);
  EXPECT_GE(r.odometry.translation_rel_sd, 0.01);
  EXPECT_GE(r.odometry.heading_sd_deg_per_m, 0.5);
  EXPECT_EQ(World::preset("realistic")->name, "realistic");
  EXPECT_TRUE(World::preset("ideal")->isIdeal());
  EXPECT_FALSE(World::preset("Ideal").has_value());
}

TEST(World, InvalidValuesNameTheirKey) {
  World w = World::realistic();
  w.calibration.focal_rel_sd = -0.1;
  std::string why;
  EXPECT_FALSE(w.isValid(&why));
  EXPECT_NE(why.find("calibration.focal_rel_sd"), std::string::npos) << why;
  w = World::realistic();
  w.odometry.heading_sd_deg_per_m = std::nan("");
  EXPECT_FALSE(w.isValid(&why));
  EXPECT_NE(why.find("odometry.heading_sd_deg_per_m"), std::string::npos) << why;
  w = World::realistic();
  w.sensor.exposure_gain = 0;
  EXPECT_FALSE(w.isValid(&why));
  EXPECT_NE(why.find("sensor.exposure_gain"), std::string::npos) << why;
}

TEST(World, TheDrawIsDeterministicAndZeroWhereTheWorldIsIdeal) {
  const StereoRig rig;
  const World r = World::realistic();
  const WorldRealization a = realizeWorld(r, rig, 7), b = realizeWorld(r, rig, 7);
  EXPECT_EQ(a.truth.baseline_m, b.truth.baseline_m);
  EXPECT_EQ(a.rig.k1, b.rig.k1);
  EXPECT_EQ(a.rig.right_pitch_rad, b.rig.right_pitch_rad);
  EXPECT_EQ(a.noise_seed, b.noise_seed);
  const WorldRealization c = realizeWorld(r, rig, 8);
  EXPECT_NE(a.truth.baseline_m, c.truth.baseline_m);
  EXPECT_NE(a.noise_seed, c.noise_seed);
  World other = r;
  other.seed = 2;
  EXPECT_NE(realizeWorld(other, rig, 7).truth.focal_px, a.truth.focal_px);
  // The believed rig is the one given; a world without calibration errors renders it exactly.
  EXPECT_EQ(a.believed.focal_px, rig.focal_px);
  World no_cal = r;
  no_cal.calibration = CalibrationErrors{};
  const WorldRealization d = realizeWorld(no_cal, rig, 7);
  EXPECT_EQ(d.truth.baseline_m, rig.baseline_m);
  EXPECT_EQ(d.truth.focal_px, rig.focal_px);
  EXPECT_EQ(d.truth.cx, rig.cx);
  EXPECT_EQ(d.truth.cy, rig.cy);
  EXPECT_EQ(d.rig.right_pitch_rad, 0.0);
  EXPECT_EQ(d.rig.right_yaw_rad, 0.0);
  EXPECT_EQ(d.rig.k1, 0.0);
  // The odometry's drift does not depend on the calibration's deviations (its own stream).
  EXPECT_EQ(d.scale_drift, a.scale_drift);
  EXPECT_EQ(d.heading_drift_rad_per_m, a.heading_drift_rad_per_m);
}

// Over 4000 scenes the draws have the stated standard deviations.
TEST(World, TheDrawsHaveTheStatedDeviations) {
  const StereoRig rig;
  const World w = World::realistic();
  const CalibrationErrors& c = w.calibration;
  std::vector<double> b, f, cx, cy, vert, horiz, corner, scale, drift;
  for (std::uint64_t s = 0; s < 4000; ++s) {
    const WorldRealization r = realizeWorld(w, rig, s);
    b.push_back(r.truth.baseline_m / rig.baseline_m - 1);
    f.push_back(r.truth.focal_px / rig.focal_px - 1);
    cx.push_back(r.truth.cx - rig.cx);
    cy.push_back(r.truth.cy - rig.cy);
    vert.push_back(r.rig.right_pitch_rad * r.truth.focal_px);
    horiz.push_back(r.rig.right_yaw_rad * r.truth.focal_px);
    corner.push_back(cornerDisplacementPx(r.truth, r.rig.k1));
    scale.push_back(r.scale_drift);
    drift.push_back(r.heading_drift_rad_per_m * 180 / kPi);
  }
  expectSd(b, c.baseline_rel_sd, "baseline");
  expectSd(f, c.focal_rel_sd, "focal");
  expectSd(cx, c.principal_point_sd_px, "cx");
  expectSd(cy, c.principal_point_sd_px, "cy");
  expectSd(vert, c.vertical_misalignment_sd_px, "vertical misalignment");
  expectSd(horiz, c.horizontal_misalignment_sd_px, "horizontal misalignment");
  expectSd(corner, c.residual_distortion_sd_px, "corner distortion");
  expectSd(scale, w.odometry.scale_drift_sd, "scale drift");
  expectSd(drift, w.odometry.heading_drift_sd_deg_per_m, "heading drift");
}

// A straight path of 100 commanded steps of 1 cm: over 2000 scenes, the true pose's error against
// the odometry's has the model's statistics: along the path s D plus white noise, across it the
// heading's drift integrated, the heading h D plus white noise.
TEST(World, OdometryErrorsOverAPath) {
  World w = World::ideal();
  w.name = "odometry";
  w.seed = 3;
  w.odometry.translation_rel_sd = 0.01;
  w.odometry.heading_sd_deg_per_m = 0.5;
  w.odometry.turn_rel_sd = 0.01;
  w.odometry.scale_drift_sd = 0.01;
  w.odometry.heading_drift_sd_deg_per_m = 0.5;
  const StereoRig rig;
  const int steps = 100;
  const double step = 0.01, D = steps * step;
  std::vector<double> along, heading;
  for (std::uint64_t s = 0; s < 2000; ++s) {
    const WorldRealization r = realizeWorld(w, rig, s);
    OdometryExecutor exec(w.odometry, r);
    Pose2 odom, truth;  // heading 0: the camera looks along +x
    for (int k = 0; k < steps; ++k) {
      Pose2 next = odom;
      next.r.x() += step;
      truth = exec.execute(truth, odom, next);
      odom = next;
    }
    along.push_back(truth.r.x() - odom.r.x());
    heading.push_back(wrapAngle(truth.theta - odom.theta));
  }
  const double sd_along = std::hypot(w.odometry.scale_drift_sd * D,
                                     w.odometry.translation_rel_sd * step * std::sqrt(steps));
  const double deg = kPi / 180;
  const double sd_heading =
      std::hypot(w.odometry.heading_drift_sd_deg_per_m * deg * D,
                 w.odometry.heading_sd_deg_per_m * deg * step * std::sqrt(steps));
  expectSd(along, sd_along, "along");
  expectSd(heading, sd_heading, "heading");
  // At least 1 % of the distance and 0.5 degree per metre, the floor.
  EXPECT_GE(stats(along).sd, 0.009 * D);
  EXPECT_GE(stats(heading).sd, 0.45 * deg * D);
  // A turn in place: heading noise in proportion to the turn, no translation.
  const WorldRealization r = realizeWorld(w, rig, 1);
  OdometryExecutor exec(w.odometry, r);
  Pose2 from, to;
  to.theta = 0.5;
  const Pose2 t = exec.execute(from, from, to);
  EXPECT_EQ(t.r, from.r);
  EXPECT_NE(t.theta, 0.5);
  EXPECT_NEAR(t.theta, 0.5, 5 * 0.01 * 0.5);
}

TEST(World, ExactOdometryWithoutErrors) {
  World w = World::realistic();
  w.odometry = OdometryErrors{};
  const WorldRealization r = realizeWorld(w, StereoRig{}, 5);
  OdometryExecutor exec(w.odometry, r);
  Pose2 a, b;
  b.r = Vec2(0.01, 0.02);
  b.theta = 0.1;
  const Pose2 t = exec.execute(a, a, b);
  EXPECT_NEAR((t.r - b.r).norm(), 0.0, 1e-15);
  EXPECT_NEAR(t.theta, b.theta, 1e-15);
}

// The noise's hash: the same for the same (seed, frame, eye, pixel), another for any other, and
// its normal numbers standard.
TEST(World, PixelNoiseHash) {
  const std::uint64_t k = noiseRowKey(11, 3, 0, 40);
  EXPECT_EQ(pixelHash(k, 17), pixelHash(noiseRowKey(11, 3, 0, 40), 17));
  EXPECT_NE(pixelHash(k, 17), pixelHash(k, 18));
  EXPECT_NE(pixelNormal(k, 16), pixelNormal(k, 17));  // one group, other bits
  EXPECT_EQ(pixelNormal(k, 17), normalQuantiles()[(pixelHash(k, 4) >> 16) & 0xFFFF]);
  EXPECT_NE(k, noiseRowKey(11, 3, 1, 40));
  EXPECT_NE(k, noiseRowKey(11, 4, 0, 40));
  EXPECT_NE(k, noiseRowKey(12, 3, 0, 40));
  EXPECT_NE(k, noiseRowKey(11, 3, 0, 41));
  std::vector<double> v;
  for (int y = 0; y < 200; ++y) {
    const std::uint64_t row = noiseRowKey(5, 0, 1, y);
    for (int x = 0; x < 500; ++x) v.push_back(pixelNormal(row, x));
  }
  expectSd(v, 1.0, "pixelNormal");
  double lag = 0;  // neighbours uncorrelated
  for (std::size_t i = 1; i < v.size(); ++i) lag += v[i] * v[i - 1];
  EXPECT_NEAR(lag / static_cast<double>(v.size()), 0.0, 0.02);
}
