// The sub-pixel edge fit of a detected tag's black square (detect/edge_fit.hpp, E1-E2), on
// synthetic tags whose true corners are known exactly: area-sampled (each pixel the mean of
// 8 x 8 point samples) under a perspective homography.
#include <gtest/gtest.h>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "nbv/detect/edge_fit.hpp"

using namespace nbv;

namespace {

/// tag36h11 id 7: 10 x 10 bits, the black square the 8 x 8 in the middle.
cv::Mat tagBits() {
  apriltag_family_t* fam = tag36h11_create();
  image_u8_t* im = apriltag_to_image(fam, 7);
  const cv::Mat view(im->height, im->width, CV_8UC1, im->buf, static_cast<size_t>(im->stride));
  cv::Mat bits = view.clone();
  std::free(im->buf);
  std::free(im);
  tag36h11_destroy(fam);
  return bits;
}

cv::Point2d apply(const cv::Matx33d& H, double x, double y) {
  const cv::Vec3d p = H * cv::Vec3d(x, y, 1.0);
  return {p[0] / p[2], p[1] / p[2]};
}

/// The tag (bit coordinates x, y in [-5, 5], black square [-4, 4]) seen through H (bit
/// coordinates to the contract's pixel coordinates) on a grey background, each pixel the mean
/// of s x s point samples: what an ideal camera integrating over its pixels records.
cv::Mat renderTag(const cv::Matx33d& H, cv::Size size, int s = 8, double background = 140) {
  const cv::Mat bits = tagBits();
  const cv::Matx33d Hi = H.inv();
  cv::Mat img(size, CV_8UC1);
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u) {
      double sum = 0;
      for (int a = 0; a < s; ++a)
        for (int b = 0; b < s; ++b) {
          const cv::Point2d t = apply(Hi, u + (a + 0.5) / s, v + (b + 0.5) / s);
          const int col = static_cast<int>(std::floor(t.x + 5)),
                    row = static_cast<int>(std::floor(t.y + 5));
          sum += (col >= 0 && col < 10 && row >= 0 && row < 10) ? bits.at<uint8_t>(row, col)
                                                                : background;
        }
      img.at<uint8_t>(v, u) = cv::saturate_cast<uint8_t>(sum / (s * s));
    }
  return img;
}

/// A homography that shows the tag about `side` px wide, turned and foreshortened.
cv::Matx33d perspective(double side, cv::Point2d at) {
  const double h = side / 2;
  const std::vector<cv::Point2f> from = {{-5, -5}, {5, -5}, {5, 5}, {-5, 5}};
  const std::vector<cv::Point2f> to = {
      cv::Point2f(static_cast<float>(at.x - h), static_cast<float>(at.y - h + 0.13 * h)),
      cv::Point2f(static_cast<float>(at.x + 0.93 * h), static_cast<float>(at.y - 0.9 * h)),
      cv::Point2f(static_cast<float>(at.x + 1.05 * h), static_cast<float>(at.y + 0.96 * h)),
      cv::Point2f(static_cast<float>(at.x - 0.97 * h), static_cast<float>(at.y + 1.02 * h))};
  return cv::Matx33d(cv::getPerspectiveTransform(from, to));
}

std::array<cv::Point2d, 4> trueCorners(const cv::Matx33d& H) {
  return {apply(H, -4, -4), apply(H, 4, -4), apply(H, 4, 4), apply(H, -4, 4)};
}

}  // namespace

// Started 0.3-0.45 px off (more than the library's error on renders), the fit puts every corner
// within 0.02 px and the centre within 0.01 px of the truth, at three sizes (4, 9 and 16 px per
// bit) and in both windings.
TEST(EdgeFit, RecoversTheTrueCornersAndCentreOfAnAreaSampledTag) {
  const std::array<cv::Point2d, 4> offsets = {cv::Point2d(0.3, -0.2), cv::Point2d(-0.25, 0.3),
                                              cv::Point2d(0.2, 0.35), cv::Point2d(-0.3, -0.25)};
  for (double side : {40.0, 90.0, 160.0}) {
    const cv::Matx33d H = perspective(side, cv::Point2d(101.3, 98.6));
    const cv::Mat img = renderTag(H, cv::Size(200, 200));
    const auto truth = trueCorners(H);
    const cv::Point2d centre_truth = apply(H, 0, 0);
    for (bool reversed : {false, true}) {
      std::array<cv::Point2d, 4> c, t;
      for (int k = 0; k < 4; ++k) {
        const int j = reversed ? 3 - k : k;
        t[k] = truth[j];
        c[k] = truth[j] + offsets[k];
      }
      cv::Point2d centre(-1, -1);
      ASSERT_TRUE(fitTagEdges(img, 8.0, &c, &centre)) << "side " << side;
      for (int k = 0; k < 4; ++k)
        EXPECT_LT(cv::norm(c[k] - t[k]), 0.02) << "side " << side << " corner " << k;
      EXPECT_LT(cv::norm(centre - centre_truth), 0.01) << "side " << side;
    }
  }
}

// What the fit cannot measure it leaves alone: a square whose bits are under 3 px, a blank
// image, a corner the fit would move more than max_corner_shift_px, a wrong image type.
TEST(EdgeFit, RefusesWhatItCannotMeasureAndLeavesTheCornersUnchanged) {
  const cv::Matx33d H = perspective(90.0, cv::Point2d(100, 100));
  const cv::Mat img = renderTag(H, cv::Size(200, 200));
  const auto truth = trueCorners(H);
  auto refused = [](const cv::Mat& im, std::array<cv::Point2d, 4> c, double bits,
                    EdgeFitOptions o = {}) {
    const auto before = c;
    cv::Point2d centre(-7, -7);
    const bool ok = fitTagEdges(im, bits, &c, &centre, o);
    return !ok && c == before && centre == cv::Point2d(-7, -7);
  };
  // 20 px across 8 bits: 2.5 px per bit.
  const cv::Matx33d Hs = perspective(25.0, cv::Point2d(100, 100));
  EXPECT_TRUE(refused(renderTag(Hs, cv::Size(200, 200)), trueCorners(Hs), 8.0));
  EXPECT_TRUE(refused(cv::Mat(200, 200, CV_8UC1, cv::Scalar(128)), truth, 8.0));
  EdgeFitOptions tight;
  tight.max_corner_shift_px = 0.1;
  auto off = truth;
  for (auto& p : off) p += cv::Point2d(0.4, 0.0);
  EXPECT_TRUE(refused(img, off, 8.0, tight));
  cv::Mat color;
  cv::cvtColor(img, color, cv::COLOR_GRAY2BGR);
  EXPECT_TRUE(refused(color, truth, 8.0));
  EXPECT_TRUE(refused(img, truth, 0.0));
  // A tag cut by the image's edge: the profiles of its outer edge would leave the image (none is
  // read outside it), so that edge has no points.
  const cv::Matx33d He = perspective(90.0, cv::Point2d(30, 100));
  std::array<cv::Point2d, 4> cut = trueCorners(He);
  cv::Point2d centre;
  EXPECT_FALSE(fitTagEdges(renderTag(He, cv::Size(200, 200)), 8.0, &cut, &centre));
}
