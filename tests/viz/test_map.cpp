#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nbv/viz/map.hpp"

namespace nbv::viz {
namespace {

const cv::Scalar kInk(255, 0, 0);  // pure blue

// Darkest "ink-likeness" around p: true when a pixel within r of p is close to kInk.
bool inkNear(const cv::Mat& img, cv::Point2d p, int r = 1) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du) {
      const int x = u + du, y = v + dv;
      if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) continue;
      const cv::Vec3b px = img.at<cv::Vec3b>(y, x);
      if (px[0] > 200 && px[1] < 90 && px[2] < 90) return true;
    }
  return false;
}

bool whiteAround(const cv::Mat& img, cv::Point2d p, int r) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du) {
      const cv::Vec3b px = img.at<cv::Vec3b>(v + dv, u + du);
      if (px != cv::Vec3b(255, 255, 255)) return false;
    }
  return true;
}

TEST(Map, WorldPixelMappingRoundTrips) {
  const TopDownMap map(Bounds{-1.5, 2.0, -0.7, 0.9}, 800, 500);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-2, 3), uy(-1, 1);
  for (int i = 0; i < 200; ++i) {
    const Vec2 p(ux(rng), uy(rng));
    const Vec2 back = map.toWorld(map.toPixel(p));
    EXPECT_NEAR(back.x(), p.x(), 1e-12);
    EXPECT_NEAR(back.y(), p.y(), 1e-12);
    const cv::Point2d px(ux(rng) * 300, uy(rng) * 300);
    const cv::Point2d px2 = map.toPixel(map.toWorld(px));
    EXPECT_NEAR(px2.x, px.x, 1e-9);
    EXPECT_NEAR(px2.y, px.y, 1e-9);
  }
}

TEST(Map, NorthIsUpEastIsRightAndAspectIsEqual) {
  const Bounds want{0.0, 3.0, -0.5, 0.5};
  const TopDownMap map(want, 600, 600);
  const cv::Point2d o = map.toPixel({1, 0});
  const cv::Point2d north = map.toPixel({1, 1});
  const cv::Point2d east = map.toPixel({2, 0});
  EXPECT_LT(north.y, o.y);
  EXPECT_NEAR(north.x, o.x, 1e-9);
  EXPECT_GT(east.x, o.x);
  EXPECT_NEAR(east.y, o.y, 1e-9);
  EXPECT_NEAR(o.y - north.y, east.x - o.x, 1e-9);  // one metre is as long north as east
  EXPECT_NEAR(map.pixelsPerMetre(), east.x - o.x, 1e-9);
  // The shown area holds the requested one, and is centred on it.
  const Bounds& b = map.bounds();
  EXPECT_LE(b.x_min, want.x_min + 1e-12);
  EXPECT_GE(b.x_max, want.x_max - 1e-12);
  EXPECT_LE(b.y_min, want.y_min + 1e-12);
  EXPECT_GE(b.y_max, want.y_max - 1e-12);
  EXPECT_NEAR(b.centre().x(), want.centre().x(), 1e-12);
  EXPECT_NEAR(b.centre().y(), want.centre().y(), 1e-12);
  // The limiting axis fills the image: x_min at column 0, x_max at the last column.
  EXPECT_NEAR(map.toPixel({want.x_min, 0}).x, 0.0, 1e-9);
  EXPECT_NEAR(map.toPixel({want.x_max, 0}).x, 599.0, 1e-9);
}

TEST(Map, BoundsOfPointsHoldThemWithTheMargin) {
  const std::vector<Vec2> pts = {{0, 0}, {1, 2}, {-1, 0.5}};
  const Bounds b = boundsOf(pts, 0.25);
  EXPECT_DOUBLE_EQ(b.x_min, -1.25);
  EXPECT_DOUBLE_EQ(b.x_max, 1.25);
  EXPECT_DOUBLE_EQ(b.y_min, -0.25);
  EXPECT_DOUBLE_EQ(b.y_max, 2.25);
  const Bounds empty = boundsOf(std::vector<Vec2>{}, 0.1);
  EXPECT_GT(empty.width(), 0.0);
  const Bounds single = boundsOf(std::vector<Vec2>{{3, 4}}, 0.0);
  EXPECT_GT(single.width(), 0.0);
  EXPECT_TRUE(single.contains({3, 4}));
  const Bounds e = ellipseBounds({1, 2}, (Mat2() << 4e-8, 0, 0, 1e-8).finished(), 3.0);
  EXPECT_NEAR(e.x_max - 1.0, 3.0 * 2e-4, 1e-15);
  EXPECT_NEAR(e.y_max - 2.0, 3.0 * 1e-4, 1e-15);
}

// Covariance with principal axes at `angle`: major standard deviation s1, minor s2.
Mat2 rotatedCov(double angle, double s1, double s2, Vec2* v1, Vec2* v2) {
  *v1 = Vec2(std::cos(angle), std::sin(angle));
  *v2 = Vec2(-std::sin(angle), std::cos(angle));
  return s1 * s1 * (*v1) * v1->transpose() + s2 * s2 * (*v2) * v2->transpose();
}

TEST(Map, EllipseAxesLieAlongTheCovarianceEigenvectors) {
  for (double angle : {0.0, 0.5236, 1.2, 2.5}) {
    TopDownMap map(Bounds{-1, 1, -1, 1}, 600, 600);
    Vec2 v1, v2;
    const Mat2 cov = rotatedCov(angle, 0.3, 0.1, &v1, &v2);
    const Vec2 mean(0.1, -0.05);
    const double n = 2.0;  // semi-axes 0.6 and 0.2
    map.drawEstimate(mean, cov, n, kInk, Marker::Plus, 0);
    const cv::Mat& img = map.image();
    for (double sgn : {-1.0, 1.0}) {
      EXPECT_TRUE(inkNear(img, map.toPixel(mean + sgn * 0.6 * v1))) << angle;
      EXPECT_TRUE(inkNear(img, map.toPixel(mean + sgn * 0.2 * v2))) << angle;
      // Along the minor axis at the major length, and inside along the major axis: nothing.
      EXPECT_TRUE(whiteAround(img, map.toPixel(mean + sgn * 0.6 * v2), 3)) << angle;
      EXPECT_TRUE(whiteAround(img, map.toPixel(mean + sgn * 0.3 * v1), 3)) << angle;
      EXPECT_TRUE(whiteAround(img, map.toPixel(mean + sgn * 0.8 * v1), 3)) << angle;
    }
  }
}

TEST(Map, ZoomedMapShowsTheSubMillimetreEllipseOfOneTarget) {
  Vec2 v1, v2;
  const Mat2 cov = rotatedCov(0.3, 1e-4, 4e-5, &v1, &v2);  // 0.1 mm standard deviation
  const Vec2 mean(0.734, -0.218);
  TopDownMap map(ellipseBounds(mean, cov, 3.0).padded(0.2), 500, 500);
  map.drawEstimate(mean, cov, 3.0, kInk, Marker::Plus, 0);
  EXPECT_TRUE(inkNear(map.image(), map.toPixel(mean + 3e-4 * v1)));
  EXPECT_TRUE(inkNear(map.image(), map.toPixel(mean + 1.2e-4 * v2)));
  EXPECT_TRUE(whiteAround(map.image(), map.toPixel(mean), 3));
  // The ellipse spans a good part of the image.
  const cv::Point2d a = map.toPixel(mean + 3e-4 * v1), b = map.toPixel(mean - 3e-4 * v1);
  EXPECT_GT(std::hypot(a.x - b.x, a.y - b.y), 200.0);
  map.drawGrid();
  map.drawScaleBar();  // labels a sub-millimetre length without failing
}

TEST(Map, TargetMapEstimatesAreAllDrawn) {
  TopDownMap map(Bounds{-1, 1, -1, 1}, 400, 400);
  TargetMap targets;
  const Mat2 U = Mat2::Identity() * 0.01;  // 0.1 m standard deviation
  targets.update(1, {-0.5, 0.3}, U);
  targets.update(4, {0.4, -0.2}, U);
  map.drawEstimates(targets.estimates(), 3.0, kInk, true);
  for (const auto& [id, e] : targets.estimates()) {
    EXPECT_TRUE(inkNear(map.image(), map.toPixel(e.mean + Vec2(0.3, 0.0)))) << id;
    EXPECT_TRUE(inkNear(map.image(), map.toPixel(e.mean + Vec2(0.0, -0.3)))) << id;
  }
}

TEST(Map, CameraWedgeFollowsTheCommonFieldOfView) {
  TopDownMap map(Bounds{-0.5, 2.5, -1.5, 1.5}, 600, 600);
  StereoRig rig;
  Pose2 pose;
  pose.r = Vec2(0.0, 0.3);
  pose.theta = 0.4;
  const double L = 1.0;  // the wedge stays inside the map
  map.drawCamera(pose, rig, L, kInk);
  const double c = rig.fovApexDepth(), a = rig.alpha();
  for (double t : {0.3, 0.6, 0.9}) {
    // Points on both edges |x| = alpha (z - c) of the camera frame.
    EXPECT_TRUE(inkNear(map.image(), map.toPixel(pose.toGlobal({a * t * L, c + t * L}))));
    EXPECT_TRUE(inkNear(map.image(), map.toPixel(pose.toGlobal({-a * t * L, c + t * L}))));
  }
  // Behind the camera and beside the wedge: untouched.
  EXPECT_TRUE(whiteAround(map.image(), map.toPixel(pose.toGlobal({0.0, -0.5})), 3));
  EXPECT_TRUE(whiteAround(map.image(), map.toPixel(pose.toGlobal({1.0, 0.5})), 3));
  // Inside the wedge: a light tint of the colour, not the full colour.
  const cv::Point2d in = map.toPixel(pose.toGlobal({0.0, 1.0}));
  const cv::Vec3b px = map.image().at<cv::Vec3b>(static_cast<int>(in.y), static_cast<int>(in.x));
  EXPECT_EQ(px[0], 255);
  EXPECT_LT(px[1], 250);
  EXPECT_GT(px[1], 150);
}

TEST(Map, PathsPointsAndDecorationsDrawWhereExpected) {
  TopDownMap map(Bounds{-1, 1, -1, 1}, 400, 400);
  std::vector<Pose2> poses(3);
  poses[0].r = {-0.8, -0.8};
  poses[1].r = {0.0, -0.8};
  poses[2].r = {0.0, 0.6};
  map.drawPath(poses, kInk, false);
  EXPECT_TRUE(inkNear(map.image(), map.toPixel({-0.4, -0.8})));
  EXPECT_TRUE(inkNear(map.image(), map.toPixel({0.0, 0.0})));
  map.drawPoint({0.6, 0.6}, kInk, Marker::FilledCircle, 10);
  EXPECT_TRUE(inkNear(map.image(), map.toPixel({0.6, 0.6}), 0));
  map.drawTrueTarget({-0.6, 0.5}, kInk);
  EXPECT_TRUE(inkNear(map.image(), map.toPixel({-0.6, 0.5}), 0));
  // Far-away and non-finite input is clipped or skipped, not a crash.
  map.drawPath(std::vector<Vec2>{{-1e12, 0}, {1e12, 1e12}, {NAN, 0}, {0.5, 0.5}}, kInk, true);
  map.drawEstimate({1e9, 1e9}, Mat2::Identity() * 1e6, 3.0, kInk);
  map.drawEstimate({0, 0}, Mat2::Constant(NAN), 3.0, kInk);
  map.drawCamera(Pose2{{1e7, 0}, 0.0}, StereoRig{}, 1e8, kInk);
  map.drawGrid();
  map.drawLegend({{"path", kInk, true, false}, {"target", kInk, false, false, Marker::Cross}},
                 Corner::BottomRight);
  map.drawScaleBar();
  map.drawNorthArrow();
  map.drawTitle("title");
  EXPECT_EQ(map.image().size(), cv::Size(400, 400));
}

}  // namespace
}  // namespace nbv::viz
