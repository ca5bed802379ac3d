// Stereo calibration: truth recovery on rendered boards, OpenCV's own sample images, bad input.
#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "calib_test_util.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"

namespace nbv::calib {
namespace {

using test::aprilGrid;
using test::renderSet;
using test::TempDir;

void expectTruthRecovered(const BoardSpec& board, const RenderOptions& render, double min_visible) {
  StereoRig truth;  // the paper's rig: 1024 x 768, f = 731.2 px, b = 5 cm
  const auto views = renderSet(truth, board, 12, 7, render, min_visible);
  std::string why;
  auto result = calibrateStereo(views, board, CalibrationOptions{}, &why);
  ASSERT_TRUE(result) << why;
  const StereoRig& got = result->rig.rig;
  EXPECT_NEAR(got.focal_px / truth.focal_px, 1.0, 0.005) << "f = " << got.focal_px;
  EXPECT_NEAR(got.baseline_m / truth.baseline_m, 1.0, 0.005) << "b = " << got.baseline_m;
  EXPECT_EQ(got.image_width, truth.image_width);
  EXPECT_EQ(got.image_height, truth.image_height);
  EXPECT_LT(result->rms_px, 0.5);
  EXPECT_EQ(result->views_used, 12);
  ASSERT_TRUE(result->rig.model);
  EXPECT_NEAR(result->rig.model->K1.at<double>(0, 0) / truth.focal_px, 1.0, 0.005);
  EXPECT_NEAR(result->rig.model->D1.at<double>(0), render.k1, 0.01);
  EXPECT_NEAR(result->rig.model->D2.at<double>(0), render.k1, 0.01);
  ASSERT_TRUE(result->rig.rms_px);
  EXPECT_DOUBLE_EQ(*result->rig.rms_px, result->rms_px);
}

TEST(StereoCalibration, RecoversFocalAndBaselineFromRenderedChessboards) {
  expectTruthRecovered(BoardSpec{}, RenderOptions{}, 1.0);
}

TEST(StereoCalibration, RecoversFocalAndBaselineFromRenderedAprilGrids) {
  // min_visible 0.6: many views show only part of the grid, which must still count.
  expectTruthRecovered(aprilGrid(), RenderOptions{}, 0.6);
}

TEST(StereoCalibration, RecoversFocalAndBaselineFromRenderedKalibrGrids) {
  // Kalibr's aprilgrid, 2-bit tags, partial views counting.
  expectTruthRecovered(test::kalibrGrid(), RenderOptions{}, 0.6);
}

TEST(StereoCalibration, RecoversTheRigThroughKnownLensDistortion) {
  RenderOptions render;
  render.k1 = 0.04;
  render.supersample = 2;  // keeps the distorted renders quick
  expectTruthRecovered(BoardSpec{}, render, 1.0);
}

TEST(StereoCalibration, ReportListsEveryViewAndTheNumbers) {
  const StereoRig truth;
  auto views = renderSet(truth, BoardSpec{}, 5, 3);
  views[2].right = cv::Mat(views[2].right.size(), CV_8UC1, cv::Scalar(90));  // board lost
  std::string why;
  auto result = calibrateStereo(views, BoardSpec{}, CalibrationOptions{}, &why);
  ASSERT_TRUE(result) << why;
  ASSERT_EQ(result->views.size(), 5u);
  EXPECT_EQ(result->views_used, 4);
  EXPECT_FALSE(result->views[2].used);
  EXPECT_NE(result->views[2].reason.find("right image"), std::string::npos)
      << result->views[2].reason;
  const std::string report = formatReport(*result);
  EXPECT_NE(report.find("4 view(s) used, 1 rejected"), std::string::npos) << report;
  EXPECT_NE(report.find("REJECTED"), std::string::npos) << report;
  EXPECT_NE(report.find("epipolar"), std::string::npos) << report;
  EXPECT_NE(report.find("f = "), std::string::npos) << report;
  EXPECT_NE(report.find("b = "), std::string::npos) << report;
  EXPECT_GT(result->epipolar_px, 0.0);
  EXPECT_LT(result->epipolar_px, 0.5);
}

// ---- bad input: each a clear error ----

TEST(StereoCalibrationErrors, NoBoardInAnyPair) {
  std::vector<StereoImages> views(3);
  for (size_t i = 0; i < views.size(); ++i) {
    views[i].left_name = "blank_l" + std::to_string(i);
    views[i].right_name = "blank_r" + std::to_string(i);
    views[i].left = cv::Mat(240, 320, CV_8UC1, cv::Scalar(200));
    views[i].right = views[i].left.clone();
  }
  std::string why;
  EXPECT_FALSE(calibrateStereo(views, BoardSpec{}, CalibrationOptions{}, &why));
  EXPECT_NE(why.find("no board found in any of the 3 pair(s)"), std::string::npos) << why;
  EXPECT_NE(why.find("blank_l0"), std::string::npos) << why;
}

TEST(StereoCalibrationErrors, FewerViewsThanNeeded) {
  const auto views = renderSet(StereoRig{}, BoardSpec{}, 2, 5);
  std::string why;
  EXPECT_FALSE(calibrateStereo(views, BoardSpec{}, CalibrationOptions{}, &why));
  EXPECT_NE(why.find("only 2 usable stereo view(s), need at least 3"), std::string::npos) << why;
}

TEST(StereoCalibrationErrors, ImageSizesThatDiffer) {
  auto views = renderSet(StereoRig{}, BoardSpec{}, 3, 5);
  cv::resize(views[1].right, views[1].right, cv::Size(800, 600));
  std::string why;
  EXPECT_FALSE(calibrateStereo(views, BoardSpec{}, CalibrationOptions{}, &why));
  EXPECT_NE(why.find("right_1: image size 800x600 differs"), std::string::npos) << why;
}

TEST(StereoCalibrationErrors, SwappedCamerasAreDetected) {
  auto views = renderSet(StereoRig{}, BoardSpec{}, 4, 9);
  for (auto& v : views) std::swap(v.left, v.right);
  std::string why;
  EXPECT_FALSE(calibrateStereo(views, BoardSpec{}, CalibrationOptions{}, &why));
  EXPECT_NE(why.find("swap"), std::string::npos) << why;
}

TEST(StereoCalibrationErrors, UnmatchedLeftAndRightLists) {
  std::string why;
  EXPECT_FALSE(loadStereoPairs({"a.png", "b.png", "c.png"}, {"d.png", "e.png"}, &why));
  EXPECT_NE(why.find("unmatched left and right lists: 3 left image(s) but 2 right"),
            std::string::npos)
      << why;
}

TEST(StereoCalibrationErrors, UnreadableImageIsNamed) {
  TempDir dir("unreadable");
  const std::string good = dir / "good.png", bad = dir / "bad.png";
  ASSERT_TRUE(cv::imwrite(good, cv::Mat(48, 64, CV_8UC1, cv::Scalar(7))));
  std::ofstream(bad) << "this is not a png";
  std::string why;
  EXPECT_FALSE(loadStereoPairs({good}, {bad}, &why));
  EXPECT_NE(why.find(bad + ": cannot read image"), std::string::npos) << why;
  EXPECT_FALSE(loadStereoPairs({dir / "missing.png"}, {good}, &why));
  EXPECT_NE(why.find("missing.png: cannot read image"), std::string::npos) << why;
}

TEST(StereoCalibrationErrors, GlobWithoutMatchesIsNamed) {
  TempDir dir("glob");
  std::string why;
  EXPECT_FALSE(expandImageList({dir / "left*.png"}, &why));
  EXPECT_NE(why.find("no file matches"), std::string::npos) << why;
  for (const char* n : {"left_01.png", "left_00.png", "left_10.png"})
    std::ofstream((dir / n)) << "x";
  auto list = expandImageList({dir / "left_*.png", "other.png"}, &why);
  ASSERT_TRUE(list) << why;
  ASSERT_EQ(list->size(), 4u);
  EXPECT_EQ((*list)[0], dir / "left_00.png");
  EXPECT_EQ((*list)[2], dir / "left_10.png");
  EXPECT_EQ((*list)[3], "other.png");
}

// ---- OpenCV's documentation images (Debian package opencv-doc) ----

const char* kDocData = "/usr/share/doc/opencv-doc/examples/data";

// The pairs of OpenCV's stereo_calib.xml (left10/right10 are not part of the set).
std::vector<std::string> docImages(const char* side) {
  std::vector<std::string> out;
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof name, "/%s%02d.jpg", side, i);
    out.push_back(std::string(kDocData) + name);
  }
  return out;
}

// OpenCV samples/cpp/stereo_calib.cpp, the same calls on the same images (square size 1).
struct SampleResult {
  double rms = 0.0, baseline = 0.0;
  int pairs = 0;
};
// Also writes the sample's intrinsics.yml and extrinsics.yml into `out_dir`.
SampleResult runStereoCalibSample(const std::vector<std::string>& left,
                                  const std::vector<std::string>& right,
                                  const std::string& out_dir) {
  const cv::Size board(9, 6);
  std::vector<std::vector<cv::Point2f>> pts[2];
  cv::Size size;
  for (size_t i = 0; i < left.size(); ++i) {
    std::vector<cv::Point2f> found[2];
    int k = 0;
    for (; k < 2; ++k) {
      const cv::Mat img = cv::imread(k == 0 ? left[i] : right[i], cv::IMREAD_GRAYSCALE);
      if (img.empty()) break;
      size = img.size();
      bool ok = false;
      for (int scale = 1; scale <= 2 && !ok; ++scale) {
        cv::Mat timg = img;
        if (scale > 1) cv::resize(img, timg, cv::Size(), scale, scale, cv::INTER_LINEAR_EXACT);
        ok = cv::findChessboardCorners(timg, board, found[k],
                                       cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
        if (ok && scale > 1)
          for (auto& p : found[k]) p *= 1.0f / static_cast<float>(scale);
      }
      if (!ok) break;
      cv::cornerSubPix(img, found[k], cv::Size(11, 11), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
    }
    if (k == 2) {
      pts[0].push_back(found[0]);
      pts[1].push_back(found[1]);
    }
  }
  std::vector<std::vector<cv::Point3f>> obj(pts[0].size());
  for (auto& o : obj)
    for (int j = 0; j < board.height; ++j)
      for (int i = 0; i < board.width; ++i)
        o.emplace_back(static_cast<float>(i), static_cast<float>(j), 0.0f);
  cv::Mat K[2], D[2], R, T, E, F;
  K[0] = cv::initCameraMatrix2D(obj, pts[0], size, 0);
  K[1] = cv::initCameraMatrix2D(obj, pts[1], size, 0);
  SampleResult r;
  r.pairs = static_cast<int>(obj.size());
  r.rms = cv::stereoCalibrate(
      obj, pts[0], pts[1], K[0], D[0], K[1], D[1], size, R, T, E, F,
      cv::CALIB_FIX_ASPECT_RATIO + cv::CALIB_ZERO_TANGENT_DIST + cv::CALIB_USE_INTRINSIC_GUESS +
          cv::CALIB_SAME_FOCAL_LENGTH + cv::CALIB_RATIONAL_MODEL + cv::CALIB_FIX_K3 +
          cv::CALIB_FIX_K4 + cv::CALIB_FIX_K5,
      cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-5));
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K[0], D[0], K[1], D[1], size, R, T, R1, R2, P1, P2, Q, cv::CALIB_ZERO_DISPARITY,
                    1, size);
  r.baseline = std::abs(P2.at<double>(0, 3) / P2.at<double>(0, 0));
  cv::FileStorage fi(out_dir + "/intrinsics.yml", cv::FileStorage::WRITE);
  fi << "M1" << K[0] << "D1" << D[0] << "M2" << K[1] << "D2" << D[1];
  fi.release();
  cv::FileStorage fe(out_dir + "/extrinsics.yml", cv::FileStorage::WRITE);
  fe << "R" << R << "T" << T << "R1" << R1 << "R2" << R2 << "P1" << P1 << "P2" << P2 << "Q" << Q;
  fe.release();
  return r;
}

TEST(StereoCalibrationOpenCvDoc, ConsistentWithOpenCvsStereoCalibSample) {
  const auto left = docImages("left"), right = docImages("right");
  for (const auto& f : left)
    ASSERT_TRUE(std::ifstream(f).good())
        << f << " is missing: install the Debian package opencv-doc (.ci/install-deps does)";
  std::string why;
  auto views = loadStereoPairs(left, right, &why);
  ASSERT_TRUE(views) << why;
  BoardSpec board;       // 9 x 6 inner corners
  board.square_m = 1.0;  // square units, as the sample
  auto result = calibrateStereo(*views, board, CalibrationOptions{}, &why);
  ASSERT_TRUE(result) << why;
  TempDir dir("stereo_calib_sample");
  const SampleResult sample = runStereoCalibSample(left, right, dir.path().string());
  ASSERT_GE(sample.pairs, 10);
  std::cerr << "opencv-doc: ours RMS " << result->rms_px << " px, b " << result->rig.rig.baseline_m
            << " squares (" << result->views_used << " views); stereo_calib sample RMS "
            << sample.rms << " px, b " << sample.baseline << " squares (" << sample.pairs
            << " pairs)\n";
  EXPECT_LT(result->rms_px, 1.0);
  EXPECT_LT(sample.rms, 1.0);
  EXPECT_NEAR(result->rig.rig.baseline_m / sample.baseline, 1.0, 0.01)
      << "ours " << result->rig.rig.baseline_m << ", sample " << sample.baseline;
  EXPECT_EQ(result->image_size, cv::Size(640, 480));
  EXPECT_GE(result->views_used, 10) << formatReport(*result);
  // The sample's own output files are read as a rig given the image size (they hold none) and
  // the square size (their T is in squares; 25 mm assumed here).
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(640, 480)); };
  o.square_m = 0.025;
  auto sample_rig = readRig(dir / "extrinsics.yml", o, nullptr, &why);
  ASSERT_TRUE(sample_rig) << why;
  EXPECT_NEAR(sample_rig->rig.baseline_m, sample.baseline * o.square_m, 1e-9);
  EXPECT_NEAR(sample_rig->rig.baseline_m / (o.square_m * result->rig.rig.baseline_m), 1.0, 0.01);
  ASSERT_TRUE(sample_rig->model);
  EXPECT_EQ(sample_rig->rig.image_width, 640);
  EXPECT_EQ(sample_rig->rig.image_height, 480);
  EXPECT_GE(sample_rig->model->D1.total(), 8u);  // the rational model's coefficients
}

}  // namespace
}  // namespace nbv::calib
