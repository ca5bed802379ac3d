// The cell (set-membership) fusion: its constraints against brute-force quantization, the polygon
// moments against Monte-Carlo, truth containment on exact point targets, empty-set recovery.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>

#include "nbv/filter/cell_fusion.hpp"
#include "nbv/sim/point_world.hpp"

using namespace nbv;

namespace {

/// A camera pose that sees global point x at camera-frame (lateral, depth).
Pose2 poseSeeing(const Vec2& x, double lateral, double depth, double theta) {
  Pose2 p{Vec2::Zero(), theta};
  p.r = x - p.R_CtoG() * Vec2(lateral, depth);
  return p;
}

bool inCellBruteForce(const StereoRig& rig, const Pose2& pose, const Vec2& x, double iL, double iR,
                      double m, const CellConstraints& c) {
  const Vec2 p = pose.toCamera(x);
  if (!(p.y() > 0.0)) return false;
  if (c.far_bounded && p.y() > c.z_far) return false;
  const StereoColumns u = project(rig, p);
  return u.u_left >= iL - m && u.u_left <= iL + 1 + m && u.u_right >= iR - m &&
         u.u_right <= iR + 1 + m;
}

}  // namespace

TEST(CellConstraints, MatchBruteForceQuantization) {
  const StereoRig rig;
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Vec2 x(u(gen), u(gen));
    const double depth = trial % 10 == 9 ? 30.0 : 1.0 + 0.8 * u(gen);  // some far targets
    const Pose2 pose = poseSeeing(x, 0.3 * depth * u(gen), depth, kPi * u(gen));
    const double m = trial % 2 ? 0.0 : 0.8 + 0.3 * u(gen);
    const StereoColumns cols = project(rig, pose.toCamera(x));
    const double iL = std::floor(cols.u_left), iR = std::floor(cols.u_right);
    const Vec2 origin = x + Vec2(0.01, -0.02);
    const CellConstraints c =
        cellConstraints(rig, pose, cols.u_left, cols.u_right, m, 40.0, origin);
    const ConvexPolygon poly = cellPolygon(rig, pose, cols.u_left, cols.u_right, m, 40.0, origin);
    ASSERT_FALSE(poly.empty());
    EXPECT_TRUE(poly.contains(x - origin, 1e-12));
    // A grid covering the cell (its extent along the depth can be metres).
    const Mat2 R = pose.R_CtoG();
    const double z_hi = std::min(c.z_far, 45.0) * 1.05, z_lo = c.z_near * 0.95;
    for (int a = 0; a <= 60; ++a)
      for (int b = 0; b <= 60; ++b) {
        const double z = z_lo + (z_hi - z_lo) * a / 60.0;
        const double lat = (cols.u_left - rig.cx) * z / rig.focal_px - rig.baseline_m / 2 +
                           (b - 30) / 30.0 * (3.0 + 2 * m) * z / rig.focal_px;
        const Vec2 g = pose.r + R * Vec2(lat, z);
        double worst = -1e300, nearest = 1e300;
        for (int i = 0; i < c.count; ++i) {
          const double s = c.planes[i].signedDistance(g - origin);
          worst = std::max(worst, s);
          nearest = std::min(nearest, std::abs(s));
        }
        if (nearest < 1e-10) continue;  // on a boundary: either answer is right
        const bool brute = inCellBruteForce(rig, pose, g, iL, iR, m, c);
        EXPECT_EQ(worst <= 0.0, brute) << "trial " << trial << " point " << a << "," << b;
        EXPECT_EQ(poly.contains(g - origin, 0.0), brute) << "trial " << trial;
        (brute ? inside : outside)++;
      }
  }
  EXPECT_GT(inside, 1000);  // the grid did sample the cells
  EXPECT_GT(outside, 1000);
}

TEST(CellConstraints, FarBoundWhenDisparityRangeNotPositive) {
  const StereoRig rig;
  const Vec2 x(0.0, 0.0);
  const Pose2 pose = poseSeeing(x, 0.0, 40.0, 0.3);  // disparity about 0.9 px
  const StereoColumns cols = project(rig, pose.toCamera(x));
  const CellConstraints c = cellConstraints(rig, pose, cols.u_left, cols.u_right, 0.0, 60.0, x);
  EXPECT_TRUE(c.far_bounded);
  EXPECT_EQ(c.count, 5);
  bool far = false;
  const ConvexPolygon poly = cellPolygon(rig, pose, cols.u_left, cols.u_right, 0.0, 60.0, x, &far);
  EXPECT_TRUE(far);
  EXPECT_TRUE(poly.contains(Vec2::Zero(), 1e-12));
  // No vertex deeper than the far bound.
  for (const Vec2& v : poly.vertices()) EXPECT_LE(pose.toCamera(v + x).y(), 60.0 * (1 + 1e-9));
  // A near target with margin 0: bounded quadrilateral, no fifth plane.
  const Pose2 near = poseSeeing(x, 0.0, 1.0, 0.3);
  const StereoColumns cn = project(rig, near.toCamera(x));
  const CellConstraints q = cellConstraints(rig, near, cn.u_left, cn.u_right, 0.0, 60.0, x);
  EXPECT_FALSE(q.far_bounded);
  EXPECT_EQ(cellPolygon(rig, near, cn.u_left, cn.u_right, 0.0, 60.0, x).vertices().size(), 4u);
}

TEST(ConvexPolygon, MomentsMatchMonteCarlo) {
  std::mt19937_64 gen(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 6; ++trial) {
    // A random convex polygon: a square cut by random half-planes, scaled small and offset far
    // (the fusion's regime: sets micrometres wide).
    const double scale = trial < 3 ? 1.0 : 1e-5;
    const Vec2 offset = trial < 3 ? Vec2::Zero() : Vec2(1e-3, -2e-3);
    ConvexPolygon poly({Vec2(-1, -1), Vec2(1, -1), Vec2(1, 1), Vec2(-1, 1)});
    for (int k = 0; k < 5; ++k) {
      const double a = kPi * u(gen);
      ConvexPolygon next = poly;
      next.clip({Vec2(std::cos(a), std::sin(a)), 0.3 + 0.5 * std::abs(u(gen))});
      if (!next.empty()) poly = next;
    }
    std::vector<Vec2> vs = poly.vertices();
    for (Vec2& v : vs) v = offset + scale * v;
    const ConvexPolygon p(vs);
    Vec2 c;
    Mat2 cov;
    double area;
    p.moments(&c, &cov, &area);
    EXPECT_NEAR(area, p.area(), 1e-12 * scale * scale);
    // Monte-Carlo in the unit square, mapped.
    const int n = 400000;
    Vec2 sum = Vec2::Zero();
    Mat2 sum2 = Mat2::Zero();
    int hits = 0;
    for (int i = 0; i < n; ++i) {
      const Vec2 s(u(gen), u(gen));
      if (!poly.contains(s)) continue;
      ++hits;
      sum += s;
      sum2 += s * s.transpose();
    }
    const Vec2 mc_mean = sum / hits;
    const Mat2 mc_cov = sum2 / hits - mc_mean * mc_mean.transpose();
    EXPECT_NEAR(area / (scale * scale), 4.0 * hits / n, 0.01);
    EXPECT_LT(((c - offset) / scale - mc_mean).norm(), 0.005);
    EXPECT_LT((cov / (scale * scale) - mc_cov).norm(), 0.005);
    Eigen::SelfAdjointEigenSolver<Mat2> es(cov);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    EXPECT_EQ(cov, cov.transpose());
  }
}

TEST(ConvexPolygon, VertexCapIsAnOuterApproximation) {
  // A 40-gon: capping keeps it inside and adds little area.
  std::vector<Vec2> vs;
  for (int i = 0; i < 40; ++i)
    vs.emplace_back(std::cos(2 * kPi * i / 40), std::sin(2 * kPi * i / 40));
  const ConvexPolygon original(vs);
  ConvexPolygon capped = original;
  const double added = capped.capVertices(12);
  EXPECT_EQ(capped.vertices().size(), 12u);
  EXPECT_GT(added, 0.0);
  EXPECT_NEAR(capped.area(), original.area() + added, 1e-12);
  for (const Vec2& v : original.vertices()) EXPECT_TRUE(capped.contains(v, 1e-12));
  EXPECT_LT(capped.area(), 1.05 * original.area());
}

TEST(ConvexPolygon, ClipThatDoesNotCutLeavesItUnchanged) {
  ConvexPolygon p({Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)});
  EXPECT_FALSE(p.clip({Vec2(1, 0), 2.0}));
  EXPECT_EQ(p.vertices().size(), 4u);
  EXPECT_TRUE(p.clip({Vec2(1, 0), 0.5}));
  EXPECT_NEAR(p.area(), 0.5, 1e-15);
  EXPECT_TRUE(p.clip({Vec2(-1, 0), -0.75}));  // x >= 0.75: misses what is left
  EXPECT_TRUE(p.empty());
}

TEST(CellFusion, TruthInsideAfterEveryObservationWithMarginZero) {
  // Exact quantization of point targets: the truth can never leave the intersection.
  const StereoRig rig;
  const PixelNoise noise;
  std::mt19937_64 gen(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int layout = 0; layout < 12; ++layout) {
    SplitMix64 rng(trialSeed(7, layout));
    const Pose2 start{Vec2(-1.5, 0.0), 0.0};
    const std::vector<Vec2> targets = drawTargets(rng, 4, Vec2::Zero(), 1.0, rig, start);
    CellFusion cells(rig, CellOptions{});
    Pose2 pose = start;
    int observed = 0;
    for (int k = 0; k < 400; ++k) {
      // A random walk: small steps mostly, a jump now and then.
      const double step = k % 50 == 49 ? 0.2 : 1e-3;
      pose.r += step * Vec2(u(gen), u(gen));
      pose.theta = start.theta + 0.05 * u(gen);
      for (std::size_t i = 0; i < targets.size(); ++i) {
        const Vec2 p = pose.toCamera(targets[i]);
        if (!inCommonView(rig, p)) continue;
        const StereoColumns c = project(rig, p);
        const auto m = measureColumns(rig, noise, pose, c.u_left, c.u_right);
        if (!m) continue;
        cells.update(static_cast<int>(i), Observation{pose, *m});
        ++observed;
        const auto set = cells.setOf(static_cast<int>(i));
        ASSERT_TRUE(set);
        ASSERT_TRUE(set->contains(targets[i])) << "layout " << layout << " k " << k;
        ASSERT_EQ(set->empty_recoveries, 0);
        ASSERT_TRUE(set->polygon.size() <= 12u);
      }
    }
    EXPECT_GT(observed, 400);
    // The estimate is the set's centroid with an honest covariance.
    for (const auto& [id, e] : cells.estimates()) {
      const Vec2 err = e.mean - targets[id];
      EXPECT_LT(err.norm(), 2e-3);
      Eigen::SelfAdjointEigenSolver<Mat2> es(e.cov);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    }
  }
}

TEST(CellFusion, EmptySetFromAShiftedObservationIsSurvivedAndCounted) {
  const StereoRig rig;
  const PixelNoise noise;
  const Vec2 x(0.2, 0.1);
  CellFusion cells(rig, CellOptions{});
  auto observe = [&](const Pose2& pose, double shift_px) {
    const StereoColumns c = project(rig, pose.toCamera(x));
    const auto m = measureColumns(rig, noise, pose, c.u_left + shift_px, c.u_right + shift_px);
    ASSERT_TRUE(m);
    const TargetEstimate& e = cells.update(3, Observation{pose, *m});
    ASSERT_TRUE(std::isfinite(e.mean.x()) && std::isfinite(e.mean.y()));
    ASSERT_TRUE(std::isfinite(e.cov.trace()) && e.cov.trace() > 0.0);
  };
  for (int k = 0; k < 60; ++k) observe(poseSeeing(x, 0.01 * k - 0.3, 1.0, 0.02 * k), 0.0);
  ASSERT_EQ(cells.setOf(3)->empty_recoveries, 0);
  observe(poseSeeing(x, 0.05, 1.0, 0.4), 3.0);  // a detector error of 3 px
  auto set = cells.setOf(3);
  EXPECT_EQ(set->empty_recoveries, 1);
  // One outlier: the rebuild keeps the 15 cells that agree and drops it, margin unchanged.
  EXPECT_EQ(set->margin_px, 0.0);
  EXPECT_FALSE(set->polygon.empty());
  EXPECT_GT(set->area_m2, 0.0);
  EXPECT_TRUE(set->contains(x, 1e-9));
  // Later good observations bring it back onto the truth.
  for (int k = 0; k < 60; ++k) observe(poseSeeing(x, 0.3 - 0.01 * k, 1.1, -0.02 * k), 0.0);
  set = cells.setOf(3);
  EXPECT_TRUE(set->contains(x, 1e-9)) << "recoveries " << set->empty_recoveries;
  EXPECT_LT((cells.find(3)->mean - x).norm(), 2e-3);
}

TEST(Fusion, KalmanIsThePapersFilterAndNamesParse) {
  const StereoRig rig;
  const PixelNoise noise;
  KalmanFusion k;
  TargetEstimate ref;
  const Vec2 x(0.1, 0.0);
  for (int i = 0; i < 10; ++i) {
    const Pose2 pose = poseSeeing(x, 0.01 * i, 1.0, 0.05 * i);
    const StereoColumns c = project(rig, pose.toCamera(x));
    const auto m = measureColumns(rig, noise, pose, c.u_left, c.u_right);
    ASSERT_TRUE(m);
    ref = fuse(ref, m->x_G, m->U_G);
    const TargetEstimate& e = k.update(1, Observation{pose, *m});
    EXPECT_EQ(e.mean, ref.mean);
    EXPECT_EQ(e.cov, ref.cov);
  }
  EXPECT_FALSE(k.setOf(1));
  std::string why;
  const auto both = parseFusions("kalman,cells", &why);
  ASSERT_TRUE(both);
  EXPECT_EQ(both->size(), 2u);
  EXPECT_FALSE(parseFusions("kalman,kalman", &why));
  EXPECT_FALSE(parseFusions("kalman,particle", &why));
  EXPECT_NE(why.find("particle"), std::string::npos);
  EXPECT_EQ(parseFusion(toString(Fusion::Cells)), Fusion::Cells);
  CellOptions bad;
  bad.margin_px = -1;
  EXPECT_FALSE(bad.isValid(&why));
  EXPECT_NE(why.find(std::string(kCellMargin) + " must be >= 0, got -1"), std::string::npos) << why;
  EXPECT_EQ(why.find("--"), std::string::npos) << why;  // the library names values, not options
}
