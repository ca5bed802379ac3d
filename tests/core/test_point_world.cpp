// The point world with a world's error sources (simulate --world, lib/doc/world.md): the true
// rig's columns against the believed rig's, and a trial of the point study in a world that has
// calibration or odometry errors against the paper's.
#include <gtest/gtest.h>

#include <cmath>

#include "nbv/sim/point_world.hpp"
#include "nbv/study/point_study.hpp"

using namespace nbv;

namespace {

WorldRealization noErrors() {
  WorldRealization w;
  w.believed = w.truth = StereoRig{};
  return w;
}

/// One trial of the circle baseline (its path does not depend on a gradient) in `world`.
MethodTrial circleTrial(const World& world, Fusion fusion, int iterations = 5000) {
  StudyOptions opt;
  opt.seed = 2;  // every target stays in view of the circle (seed 7's leaves it at once)
  opt.trials = 1;
  opt.iterations = iterations;
  opt.methods = {Method::Circle};
  opt.fusions = {fusion};
  opt.world = world;
  return runTrial(opt, 0, true).methods.at(0);
}

}  // namespace

TEST(PointWorldTruth, WithoutErrorsTheColumnsAreTheRigsProjection) {
  const WorldRealization w = noErrors();
  for (const Vec2& p : {Vec2(0.0, 1.0), Vec2(0.3, 1.5), Vec2(-0.4, 0.8)}) {
    const StereoColumns a = projectThroughTruth(w, p), b = project(w.believed, p);
    EXPECT_EQ(a.u_left, b.u_left);
    EXPECT_EQ(a.u_right, b.u_right);
  }
}

TEST(PointWorldTruth, EachErrorMovesTheColumnsAsModelled) {
  const Vec2 p(0.2, 1.2);
  const StereoColumns ideal = project(StereoRig{}, p);
  {  // Baseline 1 % long: the disparity f b / z grows by 1 %.
    WorldRealization w = noErrors();
    w.truth.baseline_m *= 1.01;
    const StereoColumns c = projectThroughTruth(w, p);
    EXPECT_NEAR(c.u_left - c.u_right, 1.01 * (ideal.u_left - ideal.u_right), 1e-9);
  }
  {  // The right eye's yaw: the left image stays, the right one moves f (1 + tan^2) yaw.
    WorldRealization w = noErrors();
    w.rig.right_yaw_rad = 0.2 / w.truth.focal_px;  // 0.2 px at the image centre
    const StereoColumns c = projectThroughTruth(w, p);
    EXPECT_EQ(c.u_left, ideal.u_left);
    const double t = (p.x() - 0.5 * w.truth.baseline_m) / p.y();
    // First order in the yaw; the second-order term is f t (1 + t^2) yaw^2, about 1e-5 px here.
    EXPECT_NEAR(c.u_right - ideal.u_right, 0.2 * (1.0 + t * t), 2e-5);
  }
  {  // The principal point: both eyes move by its shift.
    WorldRealization w = noErrors();
    w.truth.cx += 0.3;
    const StereoColumns c = projectThroughTruth(w, p);
    EXPECT_NEAR(c.u_left - ideal.u_left, 0.3, 1e-9);
    EXPECT_NEAR(c.u_right - ideal.u_right, 0.3, 1e-9);
  }
  {  // Distortion: the image at u shows the ideal image at c + (u - c)(1 + k1 ((u - c) / f)^2).
    WorldRealization w = noErrors();
    w.rig.k1 = 0.02;
    const StereoColumns c = projectThroughTruth(w, p);
    const double f = w.truth.focal_px, cx = w.truth.cx;
    for (const auto& [u, u_ideal] :
         {std::pair{c.u_left, ideal.u_left}, {c.u_right, ideal.u_right}}) {
      const double a = u - cx;
      EXPECT_NEAR(cx + a * (1.0 + w.rig.k1 * (a / f) * (a / f)), u_ideal, 1e-6);
      EXPECT_GT(std::abs(u - u_ideal), 0.01) << "k1 must move the column";
    }
  }
}

TEST(PointWorldTruth, IdealWorldHasNoDrawAndTheRealisticOneDoes) {
  StudyOptions opt;
  EXPECT_FALSE(trialWorld(opt, 3).has_value());
  opt.world = World::realistic();
  const auto a = trialWorld(opt, 3), b = trialWorld(opt, 3), c = trialWorld(opt, 4);
  ASSERT_TRUE(a && b && c);
  EXPECT_EQ(a->truth.baseline_m, b->truth.baseline_m) << "deterministic in the trial";
  EXPECT_NE(a->truth.baseline_m, c->truth.baseline_m) << "a draw per trial";
  EXPECT_NE(a->truth.baseline_m, a->believed.baseline_m);
}

// A calibration error is a bias the fusion cannot average away: with a baseline 1 % off
// (sd 1 %, this seed draws a sizeable one) the cells' error ends well above the ideal world's,
// on the same path (the circle baseline) and the same targets, and the sets miss the truth.
TEST(PointStudyWorld, CalibrationErrorBiasesTheEstimate) {
  World cal;
  cal.name = "baseline";
  cal.seed = 5;
  cal.calibration.baseline_rel_sd = 0.01;
  StudyOptions opt;
  opt.world = cal;
  const auto draw = trialWorld(opt, 0);
  ASSERT_TRUE(draw);
  ASSERT_GT(std::abs(draw->rig.baseline_rel), 0.002);
  const MethodTrial ideal = circleTrial(World::ideal(), Fusion::Cells);
  const MethodTrial biased = circleTrial(cal, Fusion::Cells);
  EXPECT_GT(biased.final_error_m, 3.0 * ideal.final_error_m);
  int inside_ideal = 0, inside_biased = 0;
  for (int c : ideal.checkpoints.back().contains_truth) inside_ideal += c;
  for (int c : biased.checkpoints.back().contains_truth) inside_biased += c;
  EXPECT_LT(inside_biased, inside_ideal);
  const MethodTrial again = circleTrial(cal, Fusion::Cells);
  EXPECT_EQ(again.final_error_m, biased.final_error_m) << "deterministic";
}

// Odometry noise moves the true rig away from the commanded path: the estimator fuses the
// observations at the odometry's poses, and its error grows with the drift; the path it
// believes (trajectory, the odometry's) is the commanded one.
TEST(PointStudyWorld, OdometryErrorsMoveTheTrueRigOnly) {
  World odo;
  odo.name = "odometry";
  odo.seed = 2;
  odo.odometry.translation_rel_sd = 0.05;
  odo.odometry.heading_drift_sd_deg_per_m = 20.0;
  const MethodTrial ideal = circleTrial(World::ideal(), Fusion::Cells);
  const MethodTrial drifted = circleTrial(odo, Fusion::Cells);
  ASSERT_EQ(ideal.trajectory.size(), drifted.trajectory.size());
  EXPECT_GT(drifted.final_error_m, 3.0 * ideal.final_error_m);
  for (std::size_t k = 1; k < drifted.trajectory.size(); ++k)
    EXPECT_LE((drifted.trajectory[k].r - drifted.trajectory[k - 1].r).norm(),
              ideal.max_step_m * 1.5)
        << "the believed path moves by commanded steps";
}
