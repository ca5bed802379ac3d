// Each fusion's prediction of a view (FusionMap::predictCovariance) against what the fusion does
// when that view's observation comes, and the planner's use of it.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cstdint>

#include "nbv/filter/cell_fusion.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/planning/planner.hpp"
#include "nbv/sim/point_world.hpp"
#include "nbv/study/point_study.hpp"

using namespace nbv;

namespace {

const Vec2 kTruth(0.1, 0.2);

/// Observes the point target kTruth through the quantizing rig from poses along an arc.
std::vector<Pose2> arcPoses(int n, double start_angle, double step_rad) {
  std::vector<Pose2> poses;
  for (int k = 0; k < n; ++k) {
    const double a = start_angle + k * step_rad;
    const Vec2 r = kTruth + 1.2 * Vec2(std::cos(a), std::sin(a));
    poses.push_back(Pose2{r, std::atan2(kTruth.y() - r.y(), kTruth.x() - r.x())});
  }
  return poses;
}

Observation observe(const StereoRig& rig, const Pose2& pose, const Vec2& x) {
  const StereoColumns c = project(rig, pose.toCamera(x));
  const auto m = measureColumns(rig, PixelNoise{}, pose, c.u_left, c.u_right);
  EXPECT_TRUE(m.has_value());
  return Observation{pose, *m};
}

bool isSpd(const Mat2& P) {
  if ((P - P.transpose()).norm() > 1e-12 * P.norm()) return false;
  return Eigen::SelfAdjointEigenSolver<Mat2>(P).eigenvalues().minCoeff() > 0.0;
}

}  // namespace

// Kalman: the prediction is eq. (8), exactly the filter's update with the measurement eq. (7)
// gives at the estimate.
TEST(Prediction, KalmanIsItsUpdateOnThePredictedMeasurement) {
  const StereoRig rig;
  const PixelNoise noise;
  KalmanFusion k(rig, noise);
  for (const Pose2& p : arcPoses(5, kPi, 0.01)) k.update(0, observe(rig, p, kTruth));
  const Pose2 next = arcPoses(1, kPi + 0.3, 0)[0];
  const auto predicted = k.predictCovariance(0, next);
  ASSERT_TRUE(predicted);
  const TargetEstimate before = *k.find(0);
  Observation obs{next, {}};
  const Mat2 R = next.R_CtoG();
  obs.m.x_G = before.mean;
  obs.m.U_G = R * covarianceAt(rig, noise, next.toCamera(before.mean)) * R.transpose();
  const TargetEstimate& after = k.update(0, obs);
  EXPECT_LT((after.cov - *predicted).norm(), 1e-12 * predicted->norm());
  EXPECT_TRUE(isSpd(*predicted));
  EXPECT_LE(predicted->trace(), before.cov.trace());
  EXPECT_FALSE(k.predictCovariance(7, next));  // unknown target
}

// Cells: (C1) is the expectation, over the truth uniform in the set, of the second moment the
// real update leaves; checked by sampling the truth in the set and running the update.
TEST(Prediction, CellsIsTheExpectedSecondMomentOfTheRealUpdate) {
  const StereoRig rig;
  CellOptions opt;
  opt.margin_px = 0.0;
  CellFusion cells(rig, opt);
  for (const Pose2& p : arcPoses(40, kPi, 2e-4)) cells.update(0, observe(rig, p, kTruth));
  const TargetSet set = *cells.setOf(0);
  const Pose2 cand = arcPoses(1, kPi + 0.25, 0)[0];
  const auto predicted = cells.predictCovariance(0, cand);
  ASSERT_TRUE(predicted);
  EXPECT_TRUE(isSpd(*predicted));
  EXPECT_LT(predicted->trace(), cells.find(0)->cov.trace());  // a new direction cuts the set

  // Truth points uniform in the set (rejection sampling in its bounding box).
  Vec2 lo = set.polygon[0], hi = set.polygon[0];
  for (const Vec2& v : set.polygon) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  SplitMix64 rng(5);
  Mat2 sum = Mat2::Zero();
  int n = 0;
  while (n < 4000) {
    const Vec2 x(lo.x() + (hi.x() - lo.x()) * rng.uniform(),
                 lo.y() + (hi.y() - lo.y()) * rng.uniform());
    if (!set.contains(x)) continue;
    CellFusion copy = cells;
    sum += copy.update(0, observe(rig, cand, x)).cov;
    ++n;
  }
  const Mat2 mc = sum / n;
  EXPECT_NEAR(predicted->trace(), mc.trace(), 0.05 * mc.trace());
}

// Cells: a view that repeats the last one cuts nothing (its cell holds the whole set), so the
// prediction promises no gain there; the paper's eq. (8) promises one from every view.
TEST(Prediction, CellsRepeatedViewIsWorthNothing) {
  const StereoRig rig;
  CellFusion cells(rig, CellOptions{});
  const auto poses = arcPoses(30, kPi, 1e-4);
  for (const Pose2& p : poses) cells.update(0, observe(rig, p, kTruth));
  const TargetEstimate e = *cells.find(0);
  const auto again = cells.predictCovariance(0, poses.back());
  ASSERT_TRUE(again);
  EXPECT_NEAR(again->trace(), e.cov.trace(), 1e-9 * e.cov.trace());
  const Mat2 R = poses.back().R_CtoG();
  EXPECT_LT(fusedTrace(rig, PixelNoise{}, e.cov, R, poses.back().toCamera(e.mean)),
            0.9 * e.cov.trace());
}

// Subpixel: (S4) is the covariance the filter's update leaves when the observation is the one
// its state predicts.
TEST(Prediction, SubpixelIsItsUpdateOnThePredictedObservation) {
  const StereoRig rig;
  const DetectorNoise noise;
  SubpixelFusion f(rig, noise);
  const auto poses = arcPoses(30, kPi, 5e-4);
  for (const Pose2& p : poses) {
    const StereoColumns c = project(rig, p.toCamera(kTruth));
    ASSERT_TRUE(f.update(0, p, c.u_left + noise.left.mean_px, c.u_right + noise.right.mean_px));
  }
  const Pose2 cand = arcPoses(1, kPi + 30 * 5e-4 + 0.02, 0)[0];
  const auto predicted = f.predictCovariance(0, cand);
  ASSERT_TRUE(predicted);
  EXPECT_TRUE(isSpd(*predicted));
  // The observation the state predicts: the projection plus the noise states, plus the offsets.
  const auto& s = *f.state(0);
  // The noise states decay over the clock before the observation; project with the decayed
  // states by asking the fusion to update with a copy and comparing covariances only, which do
  // not depend on the observed value at the fixed point of the iteration.
  const auto u = projectGlobal(rig, cand, s.head<2>());
  ASSERT_TRUE(u);
  SubpixelFusion copy = f;
  const double change =
      *imageChangePx(rig, poses.back(), cand, s.head<2>(), noise.clock_half_size_m);
  const double g = noise.steps(change, 1);
  const double beta = s(2) * std::pow(noise.phi_bias, g);
  const double cl = s(3) * std::pow(noise.left.phi, g), cr = s(4) * std::pow(noise.right.phi, g);
  const TargetEstimate* after = copy.update(0, cand, u->x() + beta + cl + noise.left.mean_px,
                                            u->y() + beta + cr + noise.right.mean_px);
  ASSERT_TRUE(after);
  EXPECT_LT((after->cov - *predicted).norm(), 1e-6 * predicted->norm());
}

// Subpixel: a view that repeats the last one is worth less than one from a new direction the
// same distance away: its correlated noise is already known.
TEST(Prediction, SubpixelRepeatedViewIsWorthLittle) {
  const StereoRig rig;
  const DetectorNoise noise;
  SubpixelFusion f(rig, noise);
  const auto poses = arcPoses(200, kPi, 1e-4);
  for (const Pose2& p : poses) {
    const StereoColumns c = project(rig, p.toCamera(kTruth));
    ASSERT_TRUE(f.update(0, p, c.u_left, c.u_right));
  }
  const double now = f.find(0)->cov.trace();
  const double same = f.predictCovariance(0, poses.back())->trace();
  const double turned = f.predictCovariance(0, arcPoses(1, kPi + 0.1, 0)[0])->trace();
  EXPECT_LE(same, now);
  EXPECT_LT(now - same, 0.5 * (now - turned));
}

// The planner's next best view with a fusion's prediction descends that prediction: h at the
// next best view is below h at the current view, for both objectives and both fusions.
TEST(Prediction, FusionNextBestViewDescendsThePrediction) {
  const StereoRig rig;
  PointWorld world{rig, PixelNoise{}, {Vec2(0.1, 0.2), Vec2(-0.2, 0.4), Vec2(0.3, -0.1)}, {}};
  for (Fusion kind : {Fusion::Cells, Fusion::Subpixel})
    for (Method m : {Method::Supremum, Method::Centroid}) {
      auto fusion = makeFusion(kind, rig, CellOptions{});
      std::vector<TargetEstimate> est(world.targets.size());
      Pose2 pose{Vec2(-1.5, 0.0), 0.0};
      PlannerOptions opt;
      opt.rig = rig;
      opt.prediction = Prediction::Fusion;
      // The next best view of eq. (9) itself: the realized goals (subpixel) choose goals by the
      // pose the flow reaches, not by h at the current heading; the heading trim (cells) turns
      // the reached pose and leaves p_nbv as eq. (9) gives it.
      const auto planner = makePlanner(m, opt);
      int descended = 0, steps = 0;
      for (int k = 0; k < 60; ++k) {
        world.observeAndFuse(pose, fusion.get(), &est);
        std::vector<int> ids{0, 1, 2};
        const Objective o = *objectiveOf(m);
        const int worst = mostUncertain(est);
        const auto here = fusionPredictedTrace(o, *fusion, ids, worst, pose);
        const PlanResult r = planner->plan(pose, est, fusion.get());
        // The next best view as a pose at the current heading.
        const ObjectiveTarget t = selectObjectiveTarget(o, pose, est);
        const Pose2 at{t.x_G - pose.R_CtoG() * r.p_nbv, pose.theta};
        const auto there = fusionPredictedTrace(o, *fusion, ids, worst, at);
        ASSERT_TRUE(here && there);
        ++steps;
        if (*there <= *here) ++descended;
        pose = r.pose;
      }
      // Cells' prediction is piecewise smooth: allow a few steps across a kink.
      EXPECT_GE(descended, steps * 9 / 10) << toString(kind) << " " << toString(m);
    }
}

namespace {

/// Seed 29, trial 11 of the point study with the cells fusion (exact quantization): the
/// supremum's target 1, 2.3 m away, was stuck with a 23-50 mm wide set from 1 to 15 cm of
/// travel under the paper's prediction and flow.
TrialResult stuckTrial(Prediction prediction, FlowMode flow, int trial = 11, int iterations = 4000,
                       std::uint64_t seed = 29, Method method = Method::Supremum,
                       bool trim = true) {
  StudyOptions opt;
  opt.seed = seed;
  opt.first_trial = trial;
  opt.trials = 1;
  opt.iterations = iterations;
  opt.planner.trim = trim;
  opt.methods = {method};
  opt.fusions = {Fusion::Cells};
  opt.rho_by_fusion[Fusion::Cells] = defaultRho(Fusion::Cells);
  opt.planner.prediction = prediction;
  opt.planner.flow_mode = flow;
  return runTrial(opt, trial, false);
}

double worstError(const CheckpointEstimates& c, const std::vector<Vec2>& truth) {
  double worst = 0.0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    worst = std::max(worst, (c.targets[i].mean - truth[i]).norm());
  return worst;
}

/// The worst target's error when the supremum had travelled 5 cm (infinite if it never did).
double worstAt5cm(const TrialResult& t) {
  for (const auto& c : t.methods.at(0).checkpoints)
    if (c.label == "0.05") return worstError(c, t.targets);
  return std::numeric_limits<double>::infinity();
}

}  // namespace

// The stuck target, reproduced: with the paper's eq. (8) prediction and eq. (14) flow the worst
// target keeps a set tens of millimetres wide at 5 cm; the cause is that eq. (9) asks for a
// change of the target's camera-frame position at a fixed heading, which the flow realizes mostly
// by turning the camera in place (psi's lever arm |p_o| = 2.3 m): turned in place the rig sees the
// target along the same rays, its new cells do not cut the set in depth, and the supremum keeps
// asking the same target. Either remedy at that cause frees it: the cells' own prediction (which
// asks for the move that cuts) or the constant-speed flow (which translates as eq. 9 asks).
TEST(StuckTarget, Seed29Trial11SupremumCells) {
  const auto at5cm = worstAt5cm;
  const double paper = at5cm(stuckTrial(Prediction::Paper, FlowMode::Paper));
  EXPECT_GT(paper, 0.02) << "the stuck case no longer reproduces";
  EXPECT_LT(at5cm(stuckTrial(Prediction::Fusion, FlowMode::Paper)), 1e-3);
  EXPECT_LT(at5cm(stuckTrial(Prediction::Paper, FlowMode::ConstantSpeed)), 3e-3);
}

// The stuck target with the cells' own prediction (the default): seed 29, trials 44 and 67, a far
// target (2.1 and 2.3 m) kept the same thin set, a sliver along the rays a few hundredths of a
// pixel wide in the image, from 1 to 5 cm (2.5 and 3.7 mm off). Its image drifts across column
// boundaries, pushed by the barrier, which the flow of eq. (14) obeys more than psi; where a
// probe of eq. (9) found the cut, the full step asked for it on top of that drift and the
// observation jumped over the boundary. Judging the candidate goals by the pose the flow really
// reaches lands the observation on the cut.
TEST(StuckTarget, Seed29Trials44And67SupremumCellsFusionPrediction) {
  for (int trial : {44, 67}) {
    const double worst = worstAt5cm(stuckTrial(Prediction::Fusion, FlowMode::Paper, trial, 1500));
    EXPECT_LT(worst, 3e-4) << "trial " << trial;
  }
}

// Stuck targets from the tuning seeds 31 and 37, with the realized goals alone (the planner
// without the heading trim): seed 37, trial 40, centroid: target 0 (0.9 m away) 0.22 mm off at
// 5 cm, 19 times the median trial's worst target; seed 31, trial 72, supremum: target 1 0.22 mm
// off at 5 cm. Their sets are slivers a small fraction of a pixel wide; no goal's reached pose
// cut them, so the observations taught nothing until the image drifted onto a boundary. The trim
// turns the reached pose (by less than a pixel's angle) until a boundary halves the set.
TEST(StuckTarget, Seeds31And37CellsHeadingTrim) {
  struct Case {
    std::uint64_t seed;
    int trial;
    Method method;
  };
  for (const Case& c : {Case{37, 40, Method::Centroid}, Case{31, 72, Method::Supremum}}) {
    const auto at5cm = [&](bool trim) {
      return worstAt5cm(
          stuckTrial(Prediction::Fusion, FlowMode::Paper, c.trial, 1500, c.seed, c.method, trim));
    };
    EXPECT_GT(at5cm(false), 1e-4) << "seed " << c.seed << ": the stuck case no longer reproduces";
    EXPECT_LT(at5cm(true), 1e-5) << "seed " << c.seed << " trial " << c.trial;
  }
}

// Issue 18's point-study criterion, where it failed before the trim: with the boundary sweep and
// aim that the trim replaced, 8-17 supremum and 3-11 centroid trials per seed in 100 had a worst
// target above ten times the median trial's at 5 cm (their sets cut every few observations only,
// where the barrier of eq. 13 had every reachable goal flow to nearly the same view: the 13 goals'
// views of the set lay within 0.0004 px of each other in seed 29, trial 6, against 0.2 px in a
// median trial). With the trim every observation can halve the most uncertain set: in every trial
// of these 30 (seed 4242, a verification seed) the worst target at 5 cm is within ten times the
// median trial's, and that median is a thousand times below the realized goals' alone (measured:
// 0.03 against 27 micrometres for the supremum).
TEST(HeadingTrim, EveryTrialWithinTenTimesTheMedianAt5cm) {
  for (const Method m : {Method::Supremum, Method::Centroid}) {
    std::vector<double> worst;
    for (int t = 0; t < 30; ++t)
      worst.push_back(
          worstAt5cm(stuckTrial(Prediction::Fusion, FlowMode::Paper, t, 2500, 4242, m)));
    std::vector<double> sorted = worst;
    std::sort(sorted.begin(), sorted.end());
    const double median = 0.5 * (sorted[14] + sorted[15]);
    EXPECT_LT(median, 1e-6) << toString(m);
    for (int t = 0; t < 30; ++t)
      EXPECT_LE(worst[t], 10.0 * median) << toString(m) << ", trial " << t;
  }
}

// What the trim promises is what the fusion does: with the exact quantization, every observation
// for which the planner predicts a gain of the supremum's target (a boundary of the reached view
// through its set) cuts that set in the real update; and with the trim the cuts come more often
// and, landed on the set's middle, leave the worst target more than ten times closer than the
// realized goals alone after 1500 observations.
TEST(HeadingTrim, PredictedCutsAreRealCuts) {
  const StereoRig rig;
  PointWorld world{rig, PixelNoise{}, {Vec2(0.1, 0.2), Vec2(-0.2, 0.4), Vec2(0.3, -0.1)}, {}};
  int cuts_by_mode[2] = {0, 0};
  double worst_by_mode[2] = {0.0, 0.0};
  for (const bool trim : {false, true}) {
    auto fusion = makeFusion(Fusion::Cells, rig, CellOptions{});
    std::vector<TargetEstimate> est(world.targets.size());
    Pose2 pose{Vec2(-1.5, 0.0), 0.0};
    PlannerOptions opt;
    opt.rig = rig;
    opt.prediction = Prediction::Fusion;
    opt.trim = trim;
    const auto planner = makePlanner(Method::Supremum, opt);
    world.observeAndFuse(pose, fusion.get(), &est);
    int predicted = 0, cut = 0;
    for (int k = 0; k < 1500; ++k) {
      const int worst = mostUncertain(est);
      const double area = fusion->setOf(worst)->area_m2;
      const double trace = est[worst].cov.trace();
      const PlanResult r = planner->plan(pose, est, fusion.get());
      pose = r.pose;
      ASSERT_EQ(world.observeAndFuse(pose, fusion.get(), &est), 0);
      const bool real_cut = fusion->setOf(worst)->area_m2 < area * (1.0 - 1e-9);
      if (r.predicted_trace < trace * (1.0 - 1e-6)) {
        ++predicted;
        EXPECT_TRUE(real_cut) << "trim " << trim << ", observation " << k;
      }
      cut += real_cut;
    }
    EXPECT_GT(predicted, 0);
    cuts_by_mode[trim] = cut;
    for (std::size_t i = 0; i < est.size(); ++i)
      worst_by_mode[trim] = std::max(worst_by_mode[trim], (est[i].mean - world.targets[i]).norm());
  }
  EXPECT_GT(cuts_by_mode[1], cuts_by_mode[0]);
  EXPECT_LT(worst_by_mode[1], 0.1 * worst_by_mode[0]);
}

// The constant-speed flow travels exactly the step at every observation where it moves, and never
// lets a target leave the common field of view: over random layouts, both objectives, with the
// cells fusion observing the true targets.
TEST(ConstantSpeedFlow, TravelsTheStepAndKeepsEveryTargetInView) {
  StudyOptions opt;
  opt.seed = 41;
  opt.trials = 12;
  opt.iterations = 2500;
  opt.methods = {Method::Supremum, Method::Centroid};
  opt.fusions = {Fusion::Cells, Fusion::Kalman};
  opt.planner.flow_mode = FlowMode::ConstantSpeed;
  const auto results = runStudy(opt);
  for (const TrialResult& t : results)
    for (const MethodTrial& m : t.methods) {
      EXPECT_EQ(m.out_of_view, 0) << toString(m.method) << " trial " << t.trial;
      EXPECT_GT(m.min_g, 0.0) << toString(m.method) << " trial " << t.trial;
      EXPECT_LE(m.max_step_m, opt.planner.step_m * (1 + 1e-9));
      // Exactly the step wherever it moved: the distance is a whole number of steps.
      const double steps = m.distance_m / opt.planner.step_m;
      EXPECT_NEAR(steps, std::round(steps), 1e-6 * steps) << toString(m.method);
      EXPECT_GT(m.distance_m, 0.5 * opt.iterations * opt.planner.step_m) << toString(m.method);
    }
}
