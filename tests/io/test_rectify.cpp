#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "io_test_util.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv_test/rectify_support.hpp"

using namespace nbv;

namespace {

// A smaller rig than the paper's keeps the per-pixel maps quick to build.
StereoRig smallRig() {
  StereoRig rig;
  rig.image_width = 640;
  rig.image_height = 480;
  rig.focal_px = 320.0 / std::tan(35.0 * kPi / 180.0);
  rig.cx = 320.0;
  rig.cy = 240.0;
  rig.baseline_m = 0.05;
  return rig;
}

StereoModel idealModel(const StereoRig& rig) {
  StereoModel m;
  m.image_size = cv::Size(rig.image_width, rig.image_height);
  m.K1 = (cv::Mat_<double>(3, 3) << rig.focal_px, 0, rig.cx - 0.5, 0, rig.focal_px, rig.cy - 0.5, 0,
          0, 1);
  m.K2 = m.K1.clone();
  m.D1 = cv::Mat::zeros(1, 5, CV_64F);
  m.D2 = cv::Mat::zeros(1, 5, CV_64F);
  m.R = cv::Mat::eye(3, 3, CV_64F);
  m.T = (cv::Mat_<double>(3, 1) << -rig.baseline_m, 0, 0);
  return m;
}

// Image of Gaussian blobs (sigma 1.5 px) centred at `centres` (nbv convention: pixel (i, j)
// has its centre at (i + 0.5, j + 0.5)).
cv::Mat blobImage(cv::Size size, const std::vector<cv::Point2d>& centres) {
  cv::Mat img(size, CV_32FC1, cv::Scalar(0));
  const double s2 = 2.0 * 1.5 * 1.5;
  for (const auto& c : centres)
    for (int v = std::max(0, int(c.y) - 8); v < std::min(size.height, int(c.y) + 9); ++v)
      for (int u = std::max(0, int(c.x) - 8); u < std::min(size.width, int(c.x) + 9); ++u) {
        const double du = u + 0.5 - c.x, dv = v + 0.5 - c.y;
        img.at<float>(v, u) += static_cast<float>(std::exp(-(du * du + dv * dv) / s2));
      }
  return img;
}

// Intensity-weighted centroid (nbv convention) in a window of radius r around `guess`.
cv::Point2d centroid(const cv::Mat& img, cv::Point2d guess, int r = 6) {
  double sw = 0, su = 0, sv = 0;
  for (int v = int(guess.y) - r; v <= int(guess.y) + r; ++v)
    for (int u = int(guess.x) - r; u <= int(guess.x) + r; ++u) {
      if (u < 0 || v < 0 || u >= img.cols || v >= img.rows) continue;
      const double w = img.at<float>(v, u);
      sw += w;
      su += w * (u + 0.5);
      sv += w * (v + 0.5);
    }
  return {su / sw, sv / sw};
}

}  // namespace

TEST(Rectifier, IdealModelKeepsTheRig) {
  const StereoRig rig = smallRig();
  std::string why;
  const auto rect = Rectifier::create(idealModel(rig), cv::Size(640, 480), &why);
  ASSERT_TRUE(rect) << why;
  const StereoRig out = rect->rectifiedRig();
  EXPECT_EQ(out.image_width, 640);
  EXPECT_EQ(out.image_height, 480);
  EXPECT_NEAR(out.focal_px, rig.focal_px, 1e-6 * rig.focal_px);
  EXPECT_NEAR(out.cx, rig.cx, 1e-6);
  EXPECT_NEAR(out.cy, rig.cy, 1e-6);
  EXPECT_NEAR(out.baseline_m, rig.baseline_m, 1e-12);
  // Rectification of an ideal pair is the identity (up to interpolation of a smooth image).
  cv::Mat img = blobImage(cv::Size(640, 480), {{100.3, 200.7}, {400.5, 50.2}});
  cv::Mat l, r;
  rect->rectify(img, img, &l, &r);
  EXPECT_LT(cv::norm(l, img, cv::NORM_INF), 1e-3);
  EXPECT_LT(cv::norm(r, img, cv::NORM_INF), 1e-3);
}

TEST(Rectifier, RectifiedPointsAreRowAlignedAndTriangulate) {
  // Random points seen by a distorted, rotated rig: after rawToRectified the rows agree and eq. (1)
  // with rectifiedRig() gives back the point in the rectified rig frame.
  const StereoRig nominal = smallRig();
  const StereoModel model = test::syntheticStereoModel(nominal);
  std::string why;
  const auto rect = Rectifier::create(model, cv::Size(640, 480), &why);
  ASSERT_TRUE(rect) << why;
  const StereoRig rr = rect->rectifiedRig();
  ASSERT_TRUE(rr.isValid(&why)) << why;
  EXPECT_NEAR(rr.baseline_m, cv::norm(model.T), 1e-12);  // rectified baseline = |T|
  std::mt19937_64 gen(3);
  std::uniform_real_distribution<double> ux(-0.5, 0.5), uy(-0.3, 0.3), uz(1.0, 4.0);
  const cv::Matx33d R1(rect->R1());
  int used = 0;
  for (int i = 0; i < 200; ++i) {
    const cv::Point3d X(ux(gen), uy(gen), uz(gen));  // left raw camera frame
    std::vector<cv::Point2d> pl, pr;
    cv::projectPoints(std::vector<cv::Point3d>{X}, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), model.K1,
                      model.D1, pl);
    cv::Mat rvec;
    cv::Rodrigues(model.R, rvec);
    cv::projectPoints(std::vector<cv::Point3d>{X}, rvec, model.T, model.K2, model.D2, pr);
    const cv::Point2d ql = rect->rawToRectified(Eye::Left, pl[0] + cv::Point2d(0.5, 0.5));
    const cv::Point2d qr = rect->rawToRectified(Eye::Right, pr[0] + cv::Point2d(0.5, 0.5));
    if (ql.x < 0 || ql.x > 640 || qr.x < 0 || qr.x > 640 || ql.y < 0 || ql.y > 480) continue;
    ++used;
    EXPECT_NEAR(ql.y, qr.y, 1e-6);
    const cv::Vec3d Xr = R1 * cv::Vec3d(X.x, X.y, X.z);  // rectified left camera frame
    const auto p = triangulate(rr, ql.x - rr.cx, qr.x - rr.cx);
    ASSERT_TRUE(p.has_value());
    // nbv's rig frame has its origin midway between the cameras: x_rig = x_left - b/2.
    EXPECT_NEAR(p->x(), Xr[0] - rr.baseline_m / 2, 1e-6 * Xr[2]);
    EXPECT_NEAR(p->y(), Xr[2], 1e-6 * Xr[2]);
    EXPECT_NEAR(ql.y - rr.cy, rr.focal_px * Xr[1] / Xr[2], 1e-6);
  }
  EXPECT_GT(used, 100);
}

TEST(Rectifier, PointMapsInvertEachOther) {
  const auto rect =
      Rectifier::create(test::syntheticStereoModel(smallRig()), cv::Size(640, 480), nullptr);
  ASSERT_TRUE(rect);
  for (Eye cam : kEyes)
    for (double v = 0.5; v < 480; v += 59.5)
      for (double u = 0.5; u < 640; u += 79.25) {
        const cv::Point2d raw = rect->rectifiedToRaw(cam, {u, v});
        const cv::Point2d back = rect->rawToRectified(cam, raw);
        EXPECT_NEAR(back.x, u, 1e-5) << toString(cam) << " " << u << "," << v;
        EXPECT_NEAR(back.y, v, 1e-5) << toString(cam) << " " << u << "," << v;
      }
}

TEST(Rectifier, WarpedImagesAreRectifiedBackToTheirFeatures) {
  // Blobs at known rectified positions; unrectify() warps them into what the distorted cameras
  // would see (checked against the point model), rectify() brings them back.
  const StereoModel model = test::syntheticStereoModel(smallRig(), -0.2, 2.0);
  std::string why;
  const auto rect = Rectifier::create(model, cv::Size(640, 480), &why);
  ASSERT_TRUE(rect) << why;
  std::vector<cv::Point2d> centres;
  for (double v = 40.3; v < 460; v += 67.1)
    for (double u = 35.7; u < 610; u += 71.9) centres.emplace_back(u, v);
  const cv::Mat ideal = blobImage(cv::Size(640, 480), centres);
  cv::Mat raw_l, raw_r;
  ASSERT_TRUE(test::unrectifyPair(model, ideal, ideal, &raw_l, &raw_r, &why)) << why;
  cv::Mat back_l, back_r;
  rect->rectify(raw_l, raw_r, &back_l, &back_r);
  double worst_raw = 0, worst_back = 0;
  for (const auto& c : centres)
    for (Eye cam : kEyes) {
      const cv::Point2d expect_raw = rect->rectifiedToRaw(cam, c);
      const cv::Point2d got_raw = centroid(cam == Eye::Left ? raw_l : raw_r, expect_raw);
      worst_raw = std::max(worst_raw, cv::norm(got_raw - expect_raw));
      const cv::Point2d got_back = centroid(cam == Eye::Left ? back_l : back_r, c);
      worst_back = std::max(worst_back, cv::norm(got_back - c));
    }
  // The warp magnifies or shrinks blobs a little, which moves centroids by a small fraction of
  // a pixel; the round trip returns them to well under a tenth of a pixel.
  EXPECT_LT(worst_raw, 0.25);
  EXPECT_LT(worst_back, 0.1);
}

TEST(Rectifier, UsesGivenRectificationMatrices) {
  StereoModel m = test::syntheticStereoModel(smallRig());
  m.R1 = cv::Mat::eye(3, 3, CV_64F);
  m.R2 = cv::Mat::eye(3, 3, CV_64F);
  m.P1 = (cv::Mat_<double>(3, 4) << 500, 0, 300, 0, 0, 500, 200, 0, 0, 0, 1, 0);
  m.P2 = (cv::Mat_<double>(3, 4) << 500, 0, 300, -500 * 0.08, 0, 500, 200, 0, 0, 0, 1, 0);
  std::string why;
  const auto rect = Rectifier::create(m, cv::Size(640, 480), &why);
  ASSERT_TRUE(rect) << why;
  const StereoRig rr = rect->rectifiedRig();
  EXPECT_EQ(rr.focal_px, 500.0);
  EXPECT_EQ(rr.cx, 300.5);  // OpenCV centre-at-i to nbv's centre-at-i+0.5
  EXPECT_EQ(rr.cy, 200.5);
  EXPECT_DOUBLE_EQ(rr.baseline_m, 0.08);
}

TEST(Rectifier, RigFileWithFullModelRoundTripsAndRectifies) {
  nbv::test::TempDir dir;
  RigFile rf;
  rf.rig = smallRig();
  rf.model = test::syntheticStereoModel(rf.rig);
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", rf, &why)) << why;
  const auto back = loadRigFile(dir / "rig.yaml", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_TRUE(back->model);
  const auto a = Rectifier::create(*rf.model, cv::Size(640, 480), &why);
  const auto b = Rectifier::create(*back->model, cv::Size(640, 480), &why);
  ASSERT_TRUE(a && b) << why;
  EXPECT_DOUBLE_EQ(a->rectifiedRig().focal_px, b->rectifiedRig().focal_px);
  EXPECT_DOUBLE_EQ(a->rectifiedRig().baseline_m, b->rectifiedRig().baseline_m);
}

TEST(Rectifier, RejectsUnusableModelsWithAReason) {
  const StereoRig rig = smallRig();
  std::string why;
  StereoModel vertical = idealModel(rig);
  vertical.T = (cv::Mat_<double>(3, 1) << 0, -0.05, 0);
  EXPECT_FALSE(Rectifier::create(vertical, cv::Size(640, 480), &why));
  EXPECT_NE(why.find("vertical"), std::string::npos) << why;

  StereoModel swapped = idealModel(rig);
  swapped.T = (cv::Mat_<double>(3, 1) << 0.05, 0, 0);
  EXPECT_FALSE(Rectifier::create(swapped, cv::Size(640, 480), &why));
  EXPECT_NE(why.find("right camera is not to the right"), std::string::npos) << why;

  StereoModel missing = idealModel(rig);
  missing.K2 = cv::Mat();
  EXPECT_FALSE(Rectifier::create(missing, cv::Size(640, 480), &why));
  EXPECT_NE(why.find("K1 D1 K2 D2 R T"), std::string::npos) << why;

  StereoModel bad_d = idealModel(rig);
  bad_d.D1 = cv::Mat::zeros(1, 3, CV_64F);
  EXPECT_FALSE(Rectifier::create(bad_d, cv::Size(640, 480), &why));
  EXPECT_NE(why.find("D1"), std::string::npos) << why;

  StereoModel bad_k = idealModel(rig);
  bad_k.K1 = cv::Mat::eye(2, 3, CV_64F);
  EXPECT_FALSE(Rectifier::create(bad_k, cv::Size(640, 480), &why));
  EXPECT_NE(why.find("K1 must be 3x3"), std::string::npos) << why;

  EXPECT_FALSE(Rectifier::create(idealModel(rig), cv::Size(0, 480), &why));
  EXPECT_NE(why.find("not positive"), std::string::npos) << why;
}
