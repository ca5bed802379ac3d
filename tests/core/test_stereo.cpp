#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "nbv/stereo/stereo_rig.hpp"

using namespace nbv;

TEST(Quantize, PixelCentreConvention) {
  EXPECT_DOUBLE_EQ(quantize(10.0), 10.5);
  EXPECT_DOUBLE_EQ(quantize(10.999), 10.5);
  EXPECT_DOUBLE_EQ(quantize(-0.2), -0.5);
}

TEST(Rotation, CameraAxesInGlobalFrame) {
  // Facing east (theta = 0): the camera's z axis is east and its x axis (right) is south.
  const Mat2 R = rotationCtoG(0.0);
  EXPECT_NEAR(R(0, 1), 1.0, 1e-15);
  EXPECT_NEAR(R(1, 0), -1.0, 1e-15);
  for (double th : {-3.0, -1.0, 0.3, 2.0, kPi}) {
    const Mat2 Rt = rotationCtoG(th);
    EXPECT_NEAR((Rt.transpose() * Rt - Mat2::Identity()).norm(), 0.0, 1e-15);
    EXPECT_NEAR(Rt.determinant(), 1.0, 1e-15);
  }
}

TEST(Triangulate, InvertsProjection) {
  const StereoRig rig;
  std::mt19937_64 gen(1);
  std::uniform_real_distribution<double> ux(-1.0, 1.0), uz(0.3, 5.0);
  for (int i = 0; i < 200; ++i) {
    const Vec2 p(ux(gen), uz(gen));
    const StereoColumns c = project(rig, p);
    const auto q = triangulate(rig, c.u_left - rig.cx, c.u_right - rig.cx);
    ASSERT_TRUE(q.has_value());
    EXPECT_NEAR((*q - p).norm(), 0.0, 1e-12 * p.norm());
  }
}

TEST(Triangulate, RejectsNonPositiveDisparity) {
  const StereoRig rig;
  std::string why;
  EXPECT_FALSE(triangulate(rig, 3.5, 3.5, nullptr, &why).has_value());
  EXPECT_NE(why.find("disparity"), std::string::npos);
  EXPECT_FALSE(triangulate(rig, 2.5, 4.5, nullptr, &why).has_value());
  EXPECT_NE(why.find("-2"), std::string::npos);
}

TEST(Triangulate, JacobianMatchesFiniteDifferences) {
  const StereoRig rig;
  const double xl = 40.5, xr = 10.5, h = 1e-5;
  Mat2 J;
  ASSERT_TRUE(triangulate(rig, xl, xr, &J).has_value());
  const Vec2 dl = (*triangulate(rig, xl + h, xr) - *triangulate(rig, xl - h, xr)) / (2 * h);
  const Vec2 dr = (*triangulate(rig, xl, xr + h) - *triangulate(rig, xl, xr - h)) / (2 * h);
  EXPECT_NEAR((J.col(0) - dl).norm() / dl.norm(), 0.0, 1e-7);
  EXPECT_NEAR((J.col(1) - dr).norm() / dr.norm(), 0.0, 1e-7);
}

TEST(Covariance, CovarianceAtAgreesWithPixelJacobian) {
  const StereoRig rig;
  const PixelNoise noise{0.25, 0.4};
  const Vec2 p(0.3, 1.7);
  const StereoColumns c = project(rig, p);
  Mat2 J;
  triangulate(rig, c.u_left - rig.cx, c.u_right - rig.cx, &J);
  const Mat2 U = covarianceAt(rig, noise, p);
  EXPECT_NEAR((U - cameraCovariance(J, noise)).norm() / U.norm(), 0.0, 1e-10);
}

TEST(Covariance, DerivativesMatchFiniteDifferences) {
  const StereoRig rig;
  const PixelNoise noise{0.25, 0.3};
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> ux(-1.0, 1.0), uz(0.2, 4.0);
  for (int i = 0; i < 50; ++i) {
    const Vec2 p(ux(gen), uz(gen));
    Mat2 dx, dz;
    covarianceAt(rig, noise, p, &dx, &dz);
    const double h = 1e-6;
    const Mat2 fx =
        (covarianceAt(rig, noise, p + Vec2(h, 0)) - covarianceAt(rig, noise, p - Vec2(h, 0))) /
        (2 * h);
    const Mat2 fz =
        (covarianceAt(rig, noise, p + Vec2(0, h)) - covarianceAt(rig, noise, p - Vec2(0, h))) /
        (2 * h);
    EXPECT_LT((dx - fx).norm(), 1e-6 * fx.norm() + 1e-18);
    EXPECT_LT((dz - fz).norm(), 1e-6 * fz.norm() + 1e-18);
  }
}

TEST(Covariance, MatchesEmpiricalCovarianceOfNoisyPixels) {
  // Moderate disparity (z = 1 m, d = 36.6 px): the first-order covariance of eq. (7) agrees with
  // the sample covariance of triangulated noisy pixel pairs within a few percent.
  const StereoRig rig;
  const PixelNoise noise;
  const Vec2 p(0.2, 1.0);
  const StereoColumns c = project(rig, p);
  std::mt19937_64 gen(42);
  std::normal_distribution<double> nl(0.0, noise.sigma_left), nr(0.0, noise.sigma_right);
  const int n = 200000;
  Vec2 mean = Vec2::Zero();
  Mat2 second = Mat2::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec2 q = *triangulate(rig, c.u_left - rig.cx + nl(gen), c.u_right - rig.cx + nr(gen));
    mean += q;
    second += q * q.transpose();
  }
  mean /= n;
  const Mat2 emp = second / n - mean * mean.transpose();
  const Mat2 U = covarianceAt(rig, noise, p);
  EXPECT_NEAR(emp(0, 0) / U(0, 0), 1.0, 0.03);
  EXPECT_NEAR(emp(1, 1) / U(1, 1), 1.0, 0.03);
  EXPECT_NEAR(emp(0, 1) / U(0, 1), 1.0, 0.03);
}

TEST(MeasureColumns, GlobalCovarianceIsRotatedAndSpd) {
  const StereoRig rig;
  const Pose2 pose{Vec2(1.0, -2.0), 0.7};
  const Vec2 p(0.1, 1.5);
  const StereoColumns c = project(rig, p);
  const auto m = measureColumns(rig, PixelNoise{}, pose, c.u_left, c.u_right);
  ASSERT_TRUE(m.has_value());
  EXPECT_DOUBLE_EQ(m->x_left, quantize(c.u_left) - rig.cx);
  EXPECT_NEAR((m->x_G - pose.toGlobal(m->p_cam)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((m->U_G - m->U_G.transpose()).norm(), 0.0, 1e-20);
  Eigen::SelfAdjointEigenSolver<Mat2> es(m->U_G);
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  // Quantization moves the estimate by at most a fraction of a pixel's worth of depth.
  EXPECT_LT((m->x_G - pose.toGlobal(p)).norm(), 0.05);
}
