#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "nbv/filter/target_estimate.hpp"

using namespace nbv;

namespace {
Mat2 randomSpd(std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Mat2 A;
  A << u(gen), u(gen), u(gen), u(gen);
  return 1e-4 * (A * A.transpose() + 0.05 * Mat2::Identity());
}
}  // namespace

TEST(Fuse, FirstMeasurementInitializes) {
  const Mat2 U = Vec2(1e-4, 2e-4).asDiagonal();
  const TargetEstimate e = fuse(TargetEstimate{}, Vec2(1, 2), U);
  EXPECT_EQ(e.updates, 1);
  EXPECT_EQ(e.mean, Vec2(1, 2));
  EXPECT_EQ(e.cov, U);
}

TEST(Fuse, MatchesLemma21AndNeverIncreasesTrace) {
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 500; ++i) {
    const TargetEstimate prior{Vec2(u(gen), u(gen)), randomSpd(gen), 1 + i % 5};
    const Mat2 U = randomSpd(gen);
    const Vec2 z(u(gen), u(gen));
    const TargetEstimate post = fuse(prior, z, U);
    const Mat2 info = fusedCovariance(prior.cov, U);
    EXPECT_LT((post.cov - info).norm(), 1e-9 * info.norm());
    EXPECT_EQ(post.cov, post.cov.transpose());
    Eigen::SelfAdjointEigenSolver<Mat2> es(post.cov);
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
    EXPECT_LE(post.cov.trace(), prior.cov.trace());
    EXPECT_LE(post.cov.trace(), U.trace() * (1 + 1e-12));
    // The information-weighted mean of the two.
    const Vec2 expect = info * (prior.cov.inverse() * prior.mean + U.inverse() * z);
    EXPECT_LT((post.mean - expect).norm(), 1e-9);
  }
}

TEST(TargetMap, KeyedById) {
  TargetMap map;
  const Mat2 U = Mat2::Identity() * 1e-4;
  map.update(7, Vec2(1, 0), U);
  map.update(3, Vec2(0, 1), U);
  map.update(7, Vec2(1.1, 0), U);
  ASSERT_EQ(map.size(), 2u);
  EXPECT_EQ(map.find(7)->updates, 2);
  EXPECT_NEAR(map.find(7)->mean.x(), 1.05, 1e-12);
  EXPECT_EQ(map.find(4), nullptr);
}
