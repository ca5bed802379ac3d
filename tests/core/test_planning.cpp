#include <gtest/gtest.h>

#include <Eigen/LU>
#include <random>

#include "nbv/planning/planner.hpp"
#include "nbv/study/point_study.hpp"

using namespace nbv;

namespace {

Mat2 randomSpd(std::mt19937_64& gen, double scale) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat2 A;
  A << u(gen), u(gen), u(gen), u(gen);
  return scale * (A * A.transpose() + 0.05 * Mat2::Identity());
}

// Relative error of an analytic derivative against a central difference, with an absolute floor
// for derivatives that vanish.
double relErr(double analytic, double numeric) {
  return std::abs(analytic - numeric) / std::max(std::abs(numeric), 1e-12);
}

}  // namespace

// Eq. (10) against finite differences of eq. (8), at random and near-degenerate inputs: a target
// far off-axis, very close to the apex, very far, and a prior much smaller or larger than U.
TEST(NbvGradient, Eq10MatchesFiniteDifferences) {
  const StereoRig rig;
  const PixelNoise noise;
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uz(0.3, 3.0), uth(-kPi, kPi);
  struct Case {
    Vec2 p;
    Mat2 prior;
  };
  std::vector<Case> cases;
  for (int i = 0; i < 100; ++i)
    cases.push_back({Vec2(ux(gen), uz(gen)), randomSpd(gen, std::pow(10.0, -7 + 3 * (i % 3)))});
  cases.push_back({Vec2(0.0, 0.1), randomSpd(gen, 1e-8)});         // near the apex
  cases.push_back({Vec2(0.69 * 2.0, 2.0), randomSpd(gen, 1e-5)});  // at the edge of the view
  cases.push_back({Vec2(0.0, 10.0), randomSpd(gen, 1e-3)});        // far, tiny disparity
  cases.push_back({Vec2(0.2, 1.0), 1e-12 * Mat2::Identity()});     // prior already tiny
  for (const Case& c : cases) {
    const Mat2 R = rotationCtoG(uth(gen));
    Vec2 g;
    fusedTrace(rig, noise, c.prior, R, c.p, &g);
    const double h = 1e-6 * c.p.norm();
    for (int v = 0; v < 2; ++v) {
      Vec2 dp = Vec2::Zero();
      dp(v) = h;
      const double num = (fusedTrace(rig, noise, c.prior, R, c.p + dp) -
                          fusedTrace(rig, noise, c.prior, R, c.p - dp)) /
                         (2 * h);
      EXPECT_LT(relErr(g(v), num), 1e-5) << "p = " << c.p.transpose() << " v = " << v;
    }
  }
}

TEST(NbvStep, MovesExactlyTheStepDownhill) {
  const StereoRig rig;
  const PixelNoise noise;
  const Mat2 R = rotationCtoG(0.3);
  const Mat2 prior = covarianceAt(rig, noise, Vec2(0.1, 1.5));
  const Vec2 p(0.1, 1.5);
  const Vec2 q = nextBestView(rig, noise, prior, R, p, 1e-4);
  EXPECT_NEAR((q - p).norm(), 1e-4, 1e-12);
  EXPECT_LT(fusedTrace(rig, noise, prior, R, q), fusedTrace(rig, noise, prior, R, p));
}

TEST(NbvObjective, SupremumPicksLargestTraceCentroidAverages) {
  std::vector<TargetEstimate> est(3);
  est[0] = {Vec2(1, 0), Mat2::Identity() * 1e-5, 1};
  est[1] = {Vec2(1, 1), Mat2::Identity() * 3e-5, 1};
  est[2] = {Vec2(2, 0), Mat2::Identity() * 2e-5, 1};
  const Pose2 pose{Vec2(-1, 0), 0.0};
  const ObjectiveTarget s = selectObjectiveTarget(Objective::Supremum, pose, est);
  EXPECT_EQ(s.index, 1);
  EXPECT_EQ(s.x_G, Vec2(1, 1));
  const ObjectiveTarget c = selectObjectiveTarget(Objective::Centroid, pose, est);
  EXPECT_NEAR((c.x_G - Vec2(4.0 / 3, 1.0 / 3)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(c.prior_G(0, 0), 2e-5, 1e-18);
  EXPECT_NEAR((c.p_cam - pose.toCamera(c.x_G)).norm(), 0.0, 1e-12);
}

// Eq. (18) and (16) against finite differences of eq. (12).
TEST(FovConstraint, GradientsMatchFiniteDifferences) {
  const StereoRig rig;
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0), uth(-kPi, kPi);
  for (int i = 0; i < 100; ++i) {
    const Vec2 r(u(gen), u(gen)), x(u(gen), u(gen));
    const double th = uth(gen);
    Vec2 gr;
    Mat2 G;
    fovConstraint(rig, r, rotationCtoG(th), x, &gr, &G);
    EXPECT_NEAR(G(0, 0), 0.0, 1e-15);
    EXPECT_NEAR(G(0, 1), -G(1, 0), 1e-12);
    const double h = 1e-6;
    for (int v = 0; v < 2; ++v) {
      Vec2 dr = Vec2::Zero();
      dr(v) = h;
      const double num = (fovConstraint(rig, r + dr, rotationCtoG(th), x) -
                          fovConstraint(rig, r - dr, rotationCtoG(th), x)) /
                         (2 * h);
      EXPECT_NEAR(gr(v), num, 1e-6 * std::max(1.0, std::abs(num)));
    }
    const double num_th = (fovConstraint(rig, r, rotationCtoG(th + h), x) -
                           fovConstraint(rig, r, rotationCtoG(th - h), x)) /
                          (2 * h);
    EXPECT_NEAR(-2.0 * G(1, 0), num_th, 1e-6 * std::max(1.0, std::abs(num_th)));
  }
}

// Eq. (19a) and (19b) against finite differences of eq. (13), at random poses and near the barrier.
TEST(ViewPotential, Eq19GradientsMatchFiniteDifferences) {
  const StereoRig rig;
  std::mt19937_64 gen(9);
  std::uniform_real_distribution<double> u(-0.5, 0.5), uth(-0.2, 0.2);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    ViewGoal goal;
    for (int t = 0; t < 4; ++t) goal.targets.push_back(Vec2(u(gen), u(gen)));
    goal.x_o = goal.targets[0];
    const Pose2 pose{Vec2(-1.5 + 0.2 * u(gen), 0.2 * u(gen)), uth(gen)};
    goal.p_nbv = pose.toCamera(goal.x_o) + Vec2(1e-4 * u(gen), 1e-4 * u(gen));
    const double rho = (i % 2) ? 1e-5 : 1e-2;  // also a barrier that dominates
    Vec2 gr;
    Mat2 G;
    double gmin;
    const double value = viewPotential(rig, goal, rho, pose.r, pose.R_CtoG(), &gr, &G, &gmin);
    if (!std::isfinite(value)) continue;
    ++checked;
    EXPECT_NEAR(G(0, 1), -G(1, 0), 1e-12 * std::max(1.0, std::abs(G(1, 0))));
    const double h = 1e-7;
    auto at = [&](const Vec2& r, double th) {
      return viewPotential(rig, goal, rho, r, rotationCtoG(th));
    };
    for (int v = 0; v < 2; ++v) {
      Vec2 dr = Vec2::Zero();
      dr(v) = h;
      const double num = (at(pose.r + dr, pose.theta) - at(pose.r - dr, pose.theta)) / (2 * h);
      EXPECT_NEAR(gr(v), num, 1e-5 * std::max(1e-3, std::abs(num))) << "case " << i;
    }
    const double num_th = (at(pose.r, pose.theta + h) - at(pose.r, pose.theta - h)) / (2 * h);
    EXPECT_NEAR(-2.0 * G(1, 0), num_th, 1e-5 * std::max(1e-3, std::abs(num_th))) << "case " << i;
  }
  EXPECT_GT(checked, 150);
}

TEST(Flow, RotationStaysInSO2AndStepLimitHoldsOver10000Steps) {
  const StereoRig rig;
  const PixelNoise noise;
  std::vector<TargetEstimate> est;
  for (const Vec2& x : {Vec2(0.3, 0.4), Vec2(-0.2, -0.5), Vec2(0.6, -0.1), Vec2(-0.5, 0.2)})
    est.push_back({x, covarianceAt(rig, noise, Vec2(0.0, 1.5)), 1});
  PlannerOptions opt;
  for (Method m : {Method::Supremum, Method::Centroid}) {
    auto planner = makePlanner(m, opt);
    Pose2 pose{Vec2(-1.5, 0.0), 0.0};
    double worst_orth = 0.0, worst_det = 0.0, max_travel = 0.0, min_g = 1e9;
    for (int k = 0; k < 10000; ++k) {
      const PlanResult r = planner->plan(pose, est);
      max_travel = std::max(max_travel, (r.pose.r - pose.r).norm());
      min_g = std::min(min_g, r.min_g);
      pose = r.pose;
      const Mat2 R = pose.R_CtoG();
      worst_orth = std::max(worst_orth, (R.transpose() * R - Mat2::Identity()).norm());
      worst_det = std::max(worst_det, std::abs(R.determinant() - 1.0));
    }
    EXPECT_LT(worst_orth, 1e-12) << toString(m);
    EXPECT_LT(worst_det, 1e-12) << toString(m);
    EXPECT_LE(max_travel, opt.step_m * (1 + 1e-9)) << toString(m);
    EXPECT_GT(min_g, 0.0) << toString(m);
    EXPECT_GT((pose.r - Vec2(-1.5, 0.0)).norm(), 0.05) << toString(m) << " did not move";
  }
}

TEST(Flow, RealizesAReachableViewAndDescends) {
  const StereoRig rig;
  ViewGoal goal;
  goal.targets = {Vec2(0, 0), Vec2(0.2, 0.3)};
  goal.x_o = goal.targets[0];
  const Pose2 start{Vec2(-1.5, 0.0), 0.0};
  goal.p_nbv = start.toCamera(goal.x_o) + Vec2(0.0, -5e-5);  // 50 um closer
  FlowOptions opt;
  opt.max_substeps = 200;
  // Without the barrier the flow realizes the view (psi -> 0).
  opt.rho = 0.0;
  const FlowResult exact = flowToView(rig, goal, start, opt);
  const double psi0 = viewPotential(rig, goal, 0.0, start.r, start.R_CtoG());
  EXPECT_LT(viewPotential(rig, goal, 0.0, exact.pose.r, exact.pose.R_CtoG()), 1e-3 * psi0);
  EXPECT_TRUE(exact.realized);
  // With it, psi_hat decreases at every flow step and the travel stays within the step.
  opt.rho = 1e-5;
  double prev = viewPotential(rig, goal, opt.rho, start.r, start.R_CtoG());
  Pose2 pose = start;
  opt.max_substeps = 1;
  for (int k = 0; k < 50; ++k) {
    const FlowResult r = flowToView(rig, goal, pose, opt);
    EXPECT_LE(r.travel_m, opt.max_travel_m * (1 + 1e-12));
    EXPECT_GT(r.min_g, 0.0);
    const double now = viewPotential(rig, goal, opt.rho, r.pose.r, r.pose.R_CtoG());
    EXPECT_LE(now, prev * (1 + 1e-12)) << "step " << k;
    prev = now;
    pose = r.pose;
  }
}

TEST(Planners, ParseMethodsRejectsUnknownNames) {
  std::string why;
  EXPECT_TRUE(parseMethods("supremum,centroid,circle,straight,oracle", &why).has_value());
  EXPECT_FALSE(parseMethods("supremum,bogus", &why).has_value());
  EXPECT_NE(why.find("bogus"), std::string::npos);
  EXPECT_FALSE(parseMethods("", &why).has_value());
}

TEST(Planners, ObjectivesAndMethodsRoundTripTheirNames) {
  for (Objective o : {Objective::Supremum, Objective::Centroid})
    EXPECT_EQ(parseObjective(toString(o)), o);
  EXPECT_FALSE(parseObjective("circle").has_value());
  // Only the two gradient methods follow an objective's next best view, the one of their name.
  for (Method m :
       {Method::Supremum, Method::Centroid, Method::Circle, Method::Straight, Method::Oracle}) {
    EXPECT_EQ(parseMethod(toString(m)), m);
    const auto o = objectiveOf(m);
    if (m == Method::Supremum || m == Method::Centroid) {
      ASSERT_TRUE(o.has_value()) << toString(m);
      EXPECT_STREQ(toString(*o), toString(m));
    } else {
      EXPECT_FALSE(o.has_value()) << toString(m);
    }
  }
}

// Full simulated trials: the barrier keeps every true target in view at every observation for
// the gradient methods and the oracle; every method respects the step; baselines' losses are
// counted, not hidden.
TEST(Study, BarrierKeepsTargetsInViewAndStepLimitHolds) {
  StudyOptions opt;
  opt.trials = 3;
  opt.iterations = 3000;
  opt.methods = {Method::Supremum, Method::Centroid, Method::Oracle, Method::Circle,
                 Method::Straight};
  opt.planner.oracle_rings = 2;
  opt.planner.oracle_directions = 8;
  opt.planner.oracle_headings = 5;
  const auto results = runStudy(opt);
  for (const TrialResult& t : results)
    for (const MethodTrial& m : t.methods) {
      EXPECT_LE(m.max_step_m, opt.planner.step_m * (1 + 1e-9)) << toString(m.method);
      if (m.method == Method::Supremum || m.method == Method::Centroid ||
          m.method == Method::Oracle) {
        EXPECT_GT(m.min_g, 0.0) << toString(m.method) << " trial " << t.trial;
        EXPECT_EQ(m.out_of_view, 0) << toString(m.method) << " trial " << t.trial;
      }
      EXPECT_GE(m.out_of_view, 0);
    }
}

TEST(Study, SameSeedSameNumbersWhateverTheThreadCount) {
  StudyOptions opt;
  opt.trials = 4;
  opt.iterations = 300;
  opt.threads = 1;
  const auto a = runStudy(opt);
  opt.threads = 3;
  const auto b = runStudy(opt);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t m = 0; m < a[i].methods.size(); ++m) {
      EXPECT_EQ(a[i].methods[m].error_on_grid, b[i].methods[m].error_on_grid);
      EXPECT_EQ(a[i].methods[m].distance_m, b[i].methods[m].distance_m);
    }
  opt.seed = 2;
  const auto c = runStudy(opt);
  EXPECT_NE(a[0].targets[0], c[0].targets[0]);
}

TEST(Study, SliceHasTheSameTrialsAsTheWholeRun) {
  StudyOptions opt;
  opt.trials = 4;
  opt.iterations = 200;
  const auto whole = runStudy(opt);
  opt.first_trial = 2;
  opt.trials = 2;
  const auto slice = runStudy(opt);
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(slice[i].trial, whole[2 + i].trial);
    EXPECT_EQ(slice[i].targets, whole[2 + i].targets);
    EXPECT_EQ(slice[i].methods[0].error_on_grid, whole[2 + i].methods[0].error_on_grid);
  }
}

// The paper's Fig. 4 on a reduced study: the gradient methods gain most early.
TEST(Study, GradientMethodsBeatBaselinesEarly) {
  StudyOptions opt;
  opt.trials = 8;
  opt.iterations = 1500;
  opt.fusions = {Fusion::Kalman};
  const auto curves = aggregate(runStudy(opt), opt);
  ASSERT_EQ(curves.size(), 4u);
  for (double d : {0.025, 0.05}) {
    const double sup = curves[0].errorAt(d, opt.grid_m), cen = curves[1].errorAt(d, opt.grid_m);
    const double circ = curves[2].errorAt(d, opt.grid_m), str = curves[3].errorAt(d, opt.grid_m);
    ASSERT_TRUE(std::isfinite(sup) && std::isfinite(cen) && std::isfinite(circ) &&
                std::isfinite(str));
    // "Clearly lower": at least a third lower than the better baseline.
    EXPECT_LT(sup, 0.67 * std::min(circ, str)) << "at " << d << " m";
    EXPECT_LT(cen, 0.67 * std::min(circ, str)) << "at " << d << " m";
  }
}

TEST(Study, OptionsValidation) {
  StudyOptions opt;
  std::string why;
  EXPECT_TRUE(opt.isValid(&why));
  opt.trials = -1;
  EXPECT_FALSE(opt.isValid(&why));
  EXPECT_NE(why.find(std::string(kStudyTrials) + " must be >= 1, got -1"), std::string::npos)
      << why;
  EXPECT_EQ(why.find("--"), std::string::npos) << why;  // the library names values, not options
  opt.trials = 1;
  opt.planner.step_m = -1;
  EXPECT_FALSE(opt.isValid(&why));
  EXPECT_NE(why.find("step"), std::string::npos);
}

// g_i keeps its value in the common field of view and turns negative elsewhere, also behind the
// rig, where eq. (12) alone is positive (the mirrored branch of the cone).
TEST(FovConstraint, SignedValueIsNegativeOutsideTheCommonView) {
  const StereoRig rig;
  const Pose2 pose{Vec2(0.5, -0.25), 0.3};
  for (const double depth : {-5.0, 5.0}) {
    const Vec2 x = pose.toGlobal(Vec2(0.0, depth));
    const double g = fovConstraint(rig, pose.r, pose.R_CtoG(), x);
    EXPECT_GT(g, 0.0) << depth;
    const double s = signedFovConstraint(rig, pose, x);
    if (inCommonView(rig, pose.toCamera(x)))
      EXPECT_EQ(s, g);
    else
      EXPECT_EQ(s, -g);
    EXPECT_EQ(s > 0.0, depth > 0.0);
  }
}

TEST(NbvObjective, MostUncertainIsTheFirstLargestTrace) {
  std::vector<TargetEstimate> est(4);
  for (int i = 0; i < 4; ++i)
    est[i] = {Vec2(i, 0), Mat2::Identity() * (i == 1 || i == 3 ? 2 : 1), 1};
  EXPECT_EQ(mostUncertain(est), 1);
  EXPECT_EQ(mostUncertain({}), 0);
}
