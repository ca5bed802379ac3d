#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "nbv/viz/frame.hpp"

namespace nbv::viz {
namespace {

TagAnnotation tag(int id, double x0, double y0, double size, bool accepted, std::string note = {}) {
  TagAnnotation t;
  t.id = id;
  t.corners = {cv::Point2d(x0, y0 + size), cv::Point2d(x0 + size, y0 + size),
               cv::Point2d(x0 + size, y0), cv::Point2d(x0, y0)};
  t.centre = {x0 + size / 2, y0 + size / 2};
  t.x_quantized = -123.5;
  t.accepted = accepted;
  t.note = std::move(note);
  return t;
}

int countNear(const cv::Mat& img, const cv::Scalar& c, int tol) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      bool ok = true;
      for (int i = 0; i < 3; ++i) ok = ok && std::abs(p[i] - static_cast<int>(c[i])) <= tol;
      n += ok;
    }
  return n;
}

TEST(Frame, AnnotateKeepsTheSizeAndDrawsTheOutline) {
  const cv::Mat gray(768, 1024, CV_8UC1, cv::Scalar(128));
  const cv::Mat out = annotateImage(gray, {tag(3, 100, 200, 80, true)});
  EXPECT_EQ(out.size(), gray.size());
  EXPECT_EQ(out.type(), CV_8UC3);
  // The left edge of the outline, halfway down, has the accepted colour.
  const cv::Vec3b p = out.at<cv::Vec3b>(240, 100);
  EXPECT_EQ(p,
            cv::Vec3b(static_cast<uchar>(kAcceptedColor[0]), static_cast<uchar>(kAcceptedColor[1]),
                      static_cast<uchar>(kAcceptedColor[2])));
  // Far from the tag the image is unchanged.
  EXPECT_EQ(out.at<cv::Vec3b>(700, 900), cv::Vec3b(128, 128, 128));
  // The input is not modified.
  EXPECT_EQ(gray.at<uchar>(240, 100), 128);
}

TEST(Frame, RejectedTagsUseTheRejectionColour) {
  const cv::Mat bgr(480, 640, CV_8UC3, cv::Scalar(90, 90, 90));
  const cv::Mat ok = annotateImage(bgr, {tag(1, 50, 100, 60, true)});
  const cv::Mat bad = annotateImage(bgr, {tag(1, 50, 100, 60, false, "disparity -2.0 <= 0")});
  EXPECT_EQ(bad.size(), bgr.size());
  EXPECT_GT(countNear(bad, kRejectedColor, 40), 50);
  EXPECT_EQ(countNear(ok, kRejectedColor, 40), 0);
  EXPECT_GT(countNear(ok, kAcceptedColor, 40), 50);
  // The note adds text (more non-background pixels than without it).
  const cv::Mat bad_no_note = annotateImage(bgr, {tag(1, 50, 100, 60, false)});
  EXPECT_GT(cv::countNonZero(cv::Mat(bad != bgr).reshape(1)),
            cv::countNonZero(cv::Mat(bad_no_note != bgr).reshape(1)));
}

TEST(Frame, AnnotateHandlesOddInputs) {
  EXPECT_TRUE(annotateImage(cv::Mat(), {tag(1, 0, 0, 10, true)}).empty());
  // Tags at or beyond the border, and a 4-channel 16-bit input.
  const cv::Mat img(120, 160, CV_16UC4, cv::Scalar(1000, 2000, 3000, 65535));
  const cv::Mat out =
      annotateImage(img, {tag(7, -30, -30, 50, true), tag(8, 150, 110, 40, false, "outside"),
                          tag(9, 1e7, -1e7, 5, true)});
  EXPECT_EQ(out.size(), img.size());
  EXPECT_EQ(out.type(), CV_8UC3);
}

TEST(Frame, ComposePutsLeftRightAndMapSideBySideWithACaption) {
  const cv::Mat left(240, 320, CV_8UC3, cv::Scalar(10, 20, 30));
  const cv::Mat right(240, 320, CV_8UC1, cv::Scalar(200));
  const cv::Mat map(400, 400, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Mat f = composeFrame(left, right, map, "frame 12  x=0.10 y=0.20 theta=0.30");
  EXPECT_EQ(f.type(), CV_8UC3);
  EXPECT_EQ(f.cols, 320 + 4 + 320 + 4 + 240);  // the map is scaled to the images' height
  EXPECT_GT(f.rows, 240);                      // caption bar below
  EXPECT_EQ(f.at<cv::Vec3b>(100, 100), cv::Vec3b(10, 20, 30));
  EXPECT_EQ(f.at<cv::Vec3b>(100, 324 + 100), cv::Vec3b(200, 200, 200));
  EXPECT_EQ(f.at<cv::Vec3b>(100, 648 + 100), cv::Vec3b(255, 255, 255));

  const cv::Mat small = composeFrame(left, right, map, "caption", 400);
  EXPECT_EQ(small.cols, 400);
  const cv::Mat no_map = composeFrame(left, cv::Mat(), cv::Mat(), "");
  EXPECT_EQ(no_map.cols, 320 + 4 + 320);
}

TEST(Png, WritesAReadableFile) {
  const std::string path =
      (std::filesystem::path(testing::TempDir()) / "nbv_viz_test.png").string();
  cv::Mat img(30, 40, CV_8UC3, cv::Scalar(1, 2, 3));
  img.at<cv::Vec3b>(5, 7) = cv::Vec3b(200, 100, 50);
  std::string why;
  ASSERT_TRUE(writePng(path, img, &why)) << why;
  const cv::Mat back = cv::imread(path, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(cv::countNonZero(cv::Mat(back != img).reshape(1)), 0);
  std::filesystem::remove(path);
}

TEST(Png, UnwritablePathFailsNamingThePath) {
  const std::string path = "/nonexistent-nbv-dir/sub/out.png";
  std::string why;
  EXPECT_FALSE(writePng(path, cv::Mat(10, 10, CV_8UC3, cv::Scalar(0)), &why));
  EXPECT_NE(why.find(path), std::string::npos) << why;
  why.clear();
  const std::string empty_path =
      (std::filesystem::path(testing::TempDir()) / "nbv_viz_empty.png").string();
  EXPECT_FALSE(writePng(empty_path, cv::Mat(), &why));
  EXPECT_NE(why.find(empty_path), std::string::npos) << why;
  EXPECT_FALSE(std::filesystem::exists(empty_path));
}

}  // namespace
}  // namespace nbv::viz
