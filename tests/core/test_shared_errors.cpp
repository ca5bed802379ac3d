// The shared errors (stereo/shared_errors.hpp, lib/doc/fusions.md "Shared errors"): the analytic
// sensitivities against finite differences of the world's own models (the true rig of
// sim/world.cpp, the odometry executor), and the consider treatment of every fusion: the shared
// part of the covariance does not shrink with more frames while the pixel part falls as 1/N, the
// covariance stays symmetric positive definite, the pixel part's trace never grows, and the cells
// widened by the shared shift keep a truth that the plain cells lose.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "nbv/filter/cell_fusion.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/sim/world.hpp"
#include "nbv/stereo/shared_errors.hpp"

using namespace nbv;

namespace {

/// The columns the world's true rig shows of camera-frame p at row v, for shared parameters c
/// (c0..c4 of the header; the pose parameters are not the rig's): the baseline, focal length and
/// principal point of realizeWorld, the right eye's column shift, and the distortion warp of the
/// image model (the image at u shows the render at cx + (u - cx)(1 + k1 r^2)), inverted by
/// fixed-point iteration.
Vec2 trueColumns(const StereoRig& believed, const Vec2& p, double v, const SharedVec& c) {
  StereoRig t = believed;
  t.baseline_m *= 1.0 + c(0);
  t.focal_px *= 1.0 + c(1);
  t.cx += c(2);
  const StereoColumns r = project(t, p);
  const double k1 = c(4) / cornerShiftPerK1(believed);
  auto warp = [&](double ur) {
    double u = ur;
    for (int i = 0; i < 50; ++i) {
      const double dx = u - t.cx, dy = v - t.cy;
      const double r2 = (dx * dx + dy * dy) / (t.focal_px * t.focal_px);
      u = t.cx + (ur - t.cx) / (1.0 + k1 * r2);
    }
    return u;
  };
  return Vec2(warp(r.u_left), warp(r.u_right + c(3)));
}

SharedErrors realisticShared() {
  return sharedErrorsOf(World::realistic());
}

/// A symmetric positive definite check: symmetric to rounding and both eigenvalues > 0.
bool spd(const Mat2& P) {
  if (std::abs(P(0, 1) - P(1, 0)) > 1e-12 * P.norm()) return false;
  const Eigen::SelfAdjointEigenSolver<Mat2> es(P);
  return es.eigenvalues().minCoeff() > 0.0;
}

}  // namespace

TEST(SharedErrors, CalibrationColumnSensitivityMatchesFiniteDifferences) {
  const StereoRig rig;
  for (const Vec2& p : {Vec2(0.3, 1.5), Vec2(-0.6, 2.0), Vec2(0.05, 0.7)}) {
    for (double v : {rig.cy, rig.cy + 120.0}) {
      const Vec2 u0 = trueColumns(rig, p, v, SharedVec::Zero());
      const SharedJacobian H =
          columnSensitivity(rig, Mat2::Identity(), p, u0.x(), u0.y(), v, nullptr);
      const double steps[5] = {1e-6, 1e-6, 1e-4, 1e-4, 1e-4};
      for (int i = 0; i < 5; ++i) {
        SharedVec c = SharedVec::Zero();
        c(i) = steps[i];
        const Vec2 up = trueColumns(rig, p, v, c);
        c(i) = -steps[i];
        const Vec2 um = trueColumns(rig, p, v, c);
        const Vec2 fd = (up - um) / (2.0 * steps[i]);
        EXPECT_NEAR(H(0, i), fd.x(), 1e-4 * std::max(1.0, std::abs(fd.x()))) << "param " << i;
        EXPECT_NEAR(H(1, i), fd.y(), 1e-4 * std::max(1.0, std::abs(fd.y()))) << "param " << i;
      }
      // The odometry columns are zero without a pose sensitivity.
      EXPECT_EQ(H.rightCols<2>().norm(), 0.0);
    }
  }
}

TEST(SharedErrors, PoseSensitivityMatchesTheOdometryExecutor) {
  // A curved path of odometry poses; the executor with drift only (s, h) against G (s, h).
  std::vector<Pose2> odom{Pose2{Vec2(0, 0), 1.2}};
  for (int k = 0; k < 40; ++k) {
    const Pose2& a = odom.back();
    odom.push_back(Pose2{a.toGlobal(Vec2(0.004, 0.01)), a.theta + 0.02});
  }
  const double s = 1e-4, h = 2e-4;  // small: the linearization's regime
  OdometryErrors e;                 // no per-step noise
  WorldRealization wr;
  wr.scale_drift = s;
  wr.heading_drift_rad_per_m = h;
  OdometryExecutor ex(e, wr);
  Pose2 truth = odom.front();
  PoseSensitivity G;
  for (std::size_t k = 1; k < odom.size(); ++k) {
    truth = ex.execute(truth, odom[k - 1], odom[k]);
    G.advance(odom[k - 1], odom[k]);
    const Eigen::Vector3d err(truth.r.x() - odom[k].r.x(), truth.r.y() - odom[k].r.y(),
                              wrapAngle(truth.theta - odom[k].theta));
    const Eigen::Vector3d lin = G.G * Vec2(s, h);
    EXPECT_NEAR(err(0), lin(0), 1e-3 * lin.head<2>().norm() + 1e-12) << k;
    EXPECT_NEAR(err(1), lin(1), 1e-3 * lin.head<2>().norm() + 1e-12) << k;
    EXPECT_NEAR(err(2), lin(2), 1e-9) << k;
  }
  EXPECT_GT(G.G.norm(), 0.0);
}

TEST(SharedErrors, PoseColumnSensitivityMatchesFiniteDifferences) {
  // The columns of a global point seen from the true pose = odometry pose + G c.
  const StereoRig rig;
  const Pose2 odom{Vec2(0.1, -0.2), 1.3};
  PoseSensitivity G;
  G.G << 0.05, -0.01, 0.02, 0.03, 0.0, 0.07;
  const Vec2 x = odom.toGlobal(Vec2(0.2, 1.6));
  auto columns = [&](double c5, double c6) {
    const Eigen::Vector3d d = G.G * Vec2(c5, c6);
    const Pose2 t{odom.r + d.head<2>(), odom.theta + d(2)};
    const StereoColumns u = project(rig, t.toCamera(x));
    return Vec2(u.u_left, u.u_right);
  };
  const Vec2 p = odom.toCamera(x);
  const Vec2 u0 = columns(0, 0);
  const SharedJacobian H = columnSensitivity(rig, odom.R_CtoG(), p, u0.x(), u0.y(), rig.cy, &G);
  const double eps = 1e-6;
  const Vec2 d5 = (columns(eps, 0) - columns(-eps, 0)) / (2 * eps);
  const Vec2 d6 = (columns(0, eps) - columns(0, -eps)) / (2 * eps);
  EXPECT_NEAR(H(0, 5), d5.x(), 1e-4 * std::abs(d5.x()) + 1e-6);
  EXPECT_NEAR(H(1, 5), d5.y(), 1e-4 * std::abs(d5.y()) + 1e-6);
  EXPECT_NEAR(H(0, 6), d6.x(), 1e-4 * std::abs(d6.x()) + 1e-6);
  EXPECT_NEAR(H(1, 6), d6.y(), 1e-4 * std::abs(d6.y()) + 1e-6);
}

namespace {

/// N noisy observations of one target from one pose, through `fusion` with the shared errors;
/// per update the covariance, its shared part and its pixel part.
struct Track {
  std::vector<Mat2> cov, shared, pixel;
};

Track feed(FusionMap& fusion, const StereoRig& rig, int n, bool shared_obs = true) {
  const Pose2 pose{Vec2(0, 0), kPi / 2};
  const Vec2 x = pose.toGlobal(Vec2(0.2, 1.5));
  const StereoColumns u = project(rig, pose.toCamera(x));
  SplitMix64 rng(7);
  Track t;
  for (int k = 0; k < n; ++k) {
    const double ul = u.u_left + 0.1 * rng.normal(), ur = u.u_right + 0.1 * rng.normal();
    auto m = measureColumns(rig, PixelNoise{}, pose, ul, ur);
    EXPECT_TRUE(m.has_value());
    Observation obs{pose, *m, k};
    obs.shared = shared_obs;
    obs.H_shared = columnSensitivity(rig, pose.R_CtoG(), m->p_cam, ul, ur, rig.cy, nullptr);
    const TargetEstimate& e = fusion.update(1, obs);
    t.cov.push_back(e.cov);
    t.shared.push_back(e.cov_shared);
    t.pixel.push_back(e.cov - e.cov_shared);
  }
  return t;
}

}  // namespace

TEST(SharedErrors, KalmanSharedPartDoesNotShrinkWhilePixelPartFallsAsOneOverN) {
  const StereoRig rig;
  KalmanFusion k(rig, PixelNoise{});
  const SharedErrors se = realisticShared();
  k.setSharedErrors(se, rig);
  const Track t = feed(k, rig, 400);
  // The bound: one measurement's own shared covariance (J_c Sigma J_c^T), whose trace every later
  // estimate keeps (all frames see the same view: the shared error is the same in each).
  const double first_shared = t.shared.front().trace();
  ASSERT_GT(first_shared, 0.0);
  for (std::size_t i = 0; i < t.cov.size(); ++i) {
    EXPECT_GE(t.shared[i].trace(), 0.99 * first_shared) << i;
    EXPECT_TRUE(spd(t.cov[i])) << i;
    if (i > 0) {
      EXPECT_LE(t.pixel[i].trace(), t.pixel[i - 1].trace() * (1 + 1e-12)) << i;
    }
  }
  // The pixel part falls as 1/N: N times it stays at the first measurement's.
  for (int n : {10, 100, 400})
    EXPECT_NEAR(n * t.pixel[n - 1].trace(), t.pixel.front().trace(), 0.05 * t.pixel.front().trace())
        << n;
  // And the total is dominated by the shared part once N is large.
  EXPECT_GT(t.shared.back().trace(), 10 * t.pixel.back().trace());
}

TEST(SharedErrors, SubpixelSharedPartDoesNotShrinkWithMoreFrames) {
  const StereoRig rig;
  SubpixelFusionMap s(rig, DetectorNoise{});
  s.setSharedErrors(realisticShared(), rig);
  const Track t = feed(s, rig, 300);
  const double first_shared = t.shared.front().trace();
  ASSERT_GT(first_shared, 0.0);
  for (std::size_t i = 0; i < t.cov.size(); ++i) {
    EXPECT_GE(t.shared[i].trace(), 0.95 * first_shared) << i;
    EXPECT_TRUE(spd(t.cov[i])) << i;
  }
  EXPECT_LT(t.pixel.back().trace(), t.pixel.front().trace());
}

TEST(SharedErrors, WithoutSharedErrorsTheFusionsAreTodays) {
  // setSharedErrors with nothing active, or observations without H: the estimates of the plain
  // fusions, bit for bit.
  const StereoRig rig;
  KalmanFusion plain(rig, PixelNoise{}), none(rig, PixelNoise{});
  none.setSharedErrors(SharedErrors{}, rig);
  const Track a = feed(plain, rig, 20, false), b = feed(none, rig, 20, true);
  for (std::size_t i = 0; i < a.cov.size(); ++i) {
    EXPECT_EQ(a.cov[i], b.cov[i]);
    EXPECT_EQ(b.shared[i], Mat2::Zero());
  }
}

TEST(SharedErrors, WidenedCellsKeepTheTruthUnderACalibrationError) {
  // The true rig differs from the believed one by about 2 sigma of the realistic calibration;
  // exact (noise-free) columns of the true rig from a short arc of poses. The plain cells lose the
  // truth; the cells widened by the shared shift keep it, and their prediction still works.
  const StereoRig rig;
  const SharedErrors se = realisticShared();
  SharedVec c = SharedVec::Zero();
  c << 2e-3, -2e-3, 0.5, 0.2, 0.3, 0, 0;
  const Vec2 x(0.1, 1.6);
  CellOptions opt{0.35};
  CellFusion plain(rig, opt), wide(rig, opt);
  wide.setSharedErrors(se, rig);
  for (int k = 0; k < 60; ++k) {
    const Pose2 pose{Vec2(-0.05 + 0.002 * k, 0.0), kPi / 2 + 0.002 * (k - 30)};
    const Vec2 p = pose.toCamera(x);
    const Vec2 u = trueColumns(rig, p, rig.cy, c);
    auto m = measureColumns(rig, PixelNoise{}, pose, u.x(), u.y());
    ASSERT_TRUE(m.has_value());
    Observation obs{pose, *m, k};
    plain.update(1, obs);
    obs.shared = true;
    obs.H_shared = columnSensitivity(rig, pose.R_CtoG(), m->p_cam, u.x(), u.y(), rig.cy, nullptr);
    const TargetEstimate& e = wide.update(1, obs);
    EXPECT_TRUE(spd(e.cov)) << k;
  }
  EXPECT_FALSE(plain.setOf(1)->contains(x));
  EXPECT_TRUE(wide.setOf(1)->contains(x));
  const auto P = wide.predictCovariance(1, Pose2{Vec2(0.07, 0.0), kPi / 2});
  ASSERT_TRUE(P.has_value());
  EXPECT_TRUE(spd(*P));
}

TEST(SharedErrors, SharedCellWithoutShiftIsThePlainWidenedCell) {
  // C = 0: the diagonal planes are redundant and the polygon is cellPolygon's.
  const StereoRig rig;
  const Pose2 pose{Vec2(0.0, 0.0), kPi / 2};
  const ConvexPolygon a = cellPolygon(rig, pose, 530.3, 505.8, 0.35, 50.0, Vec2::Zero());
  const ConvexPolygon b =
      sharedCellPolygon(rig, pose, 530.3, 505.8, 0.35, Mat2::Zero(), 50.0, Vec2::Zero());
  EXPECT_NEAR(a.area(), b.area(), 1e-9 * a.area());
}
