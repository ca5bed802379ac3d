// Rig files: the file nbv calibrate writes, and OpenCV stereo_calib's intrinsics/extrinsics pair.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/calib3d.hpp>

#include "calib_test_util.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"

namespace nbv::calib {
namespace {

using test::TempDir;

// A stereo_calib-style pair of files from a known model: f, cx, cy in OpenCV's convention.
struct SampleFiles {
  double f = 800.0, cx_cv = 319.5, cy_cv = 239.5, b = 3.3;
};
void writeStereoCalibFiles(const SampleFiles& s, const std::string& intr, const std::string& extr) {
  cv::Mat K = (cv::Mat_<double>(3, 3) << s.f, 0, s.cx_cv, 0, s.f, s.cy_cv, 0, 0, 1);
  cv::Mat D = cv::Mat::zeros(1, 8, CV_64F);
  cv::FileStorage fi(intr, cv::FileStorage::WRITE);
  fi << "M1" << K << "D1" << D << "M2" << K << "D2" << D;
  fi.release();
  cv::Mat R = cv::Mat::eye(3, 3, CV_64F), T = (cv::Mat_<double>(3, 1) << -s.b, 0, 0);
  cv::Mat R1, R2, P1, P2, Q;
  cv::stereoRectify(K, D, K, D, cv::Size(640, 480), R, T, R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 1, cv::Size(640, 480));
  cv::FileStorage fe(extr, cv::FileStorage::WRITE);
  fe << "R" << R << "T" << T << "R1" << R1 << "R2" << R2 << "P1" << P1 << "P2" << P2 << "Q" << Q;
}

TEST(RigFiles, StereoCalibPairIsReadFromEitherFileOrTheFolder) {
  TempDir dir("stereo_calib");
  const SampleFiles s;
  writeStereoCalibFiles(s, dir / "intrinsics.yml", dir / "extrinsics.yml");
  // The image size: given (e.g. by a sequence's first image), never guessed from cx. T is in
  // squares of 3 cm.
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(640, 480)); };
  o.square_m = 0.03;
  for (const std::string& path :
       {dir / "intrinsics.yml", dir / "extrinsics.yml", dir.path().string()}) {
    std::string why;
    auto rf = readRig(path, o, nullptr, &why);
    ASSERT_TRUE(rf) << path << ": " << why;
    EXPECT_NEAR(rf->rig.focal_px, s.f, 1e-6) << path;
    EXPECT_NEAR(rf->rig.baseline_m, s.b * o.square_m, 1e-9) << path;
    EXPECT_NEAR(rf->rig.cx, s.cx_cv + 0.5, 1e-6) << path;  // nbv's pixel convention
    EXPECT_NEAR(rf->rig.cy, s.cy_cv + 0.5, 1e-6) << path;
    EXPECT_EQ(rf->rig.image_width, 640) << path;
    EXPECT_EQ(rf->rig.image_height, 480) << path;
    ASSERT_TRUE(rf->model) << path;
    EXPECT_TRUE(rf->model->canRectify());
    // Without a size, loadRigFile (run's --rig) refuses them, saying why.
    EXPECT_FALSE(loadRigFile(path, &why));
    EXPECT_NE(why.find("hold no image size"), std::string::npos) << why;
  }
}

TEST(RigFiles, StereoCalibPairKeepsAPrefix) {
  TempDir dir("stereo_calib_prefix");
  writeStereoCalibFiles(SampleFiles{}, dir / "cam_intrinsics.yml", dir / "cam_extrinsics.yml");
  std::string why;
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(640, 480)); };
  o.square_m = 0.03;
  EXPECT_TRUE(readRig(dir / "cam_extrinsics.yml", o, nullptr, &why)) << why;
}

TEST(RigFiles, StereoCalibMissingPartnerOrMatrixIsNamed) {
  TempDir dir("stereo_calib_bad");
  writeStereoCalibFiles(SampleFiles{}, dir / "intrinsics.yml", dir / "other.yml");
  std::string why;
  EXPECT_FALSE(loadRigFile(dir / "intrinsics.yml", &why));
  EXPECT_NE(why.find("extrinsics.yml: cannot open"), std::string::npos) << why;
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(640, 480)); };
  {
    cv::FileStorage fs(dir / "extrinsics.yml", cv::FileStorage::WRITE);
    fs << "R" << cv::Mat::eye(3, 3, CV_64F) << "P1" << cv::Mat::eye(3, 4, CV_64F) << "P2"
       << cv::Mat::eye(3, 4, CV_64F);
  }
  EXPECT_FALSE(readRig(dir / "intrinsics.yml", o, nullptr, &why));
  EXPECT_NE(why.find("missing matrix 'T'"), std::string::npos) << why;
  EXPECT_FALSE(loadRigFile(dir / "nothing_here", &why));
}

TEST(RigFiles, CalibratedRigIsReadBackWithTheSameFocalAndBaseline) {
  // loadRigFile is what run and replay (and scene files naming a rig) read.
  const StereoRig truth;
  const auto views = test::renderSet(truth, BoardSpec{}, 6, 21);
  std::string why;
  auto result = calibrateStereo(views, BoardSpec{}, CalibrationOptions{}, &why);
  ASSERT_TRUE(result) << why;
  TempDir dir("readback");
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", result->rig, &why)) << why;
  auto back = loadRigFile(dir / "rig.yaml", &why);
  ASSERT_TRUE(back) << why;
  EXPECT_DOUBLE_EQ(back->rig.focal_px, result->rig.rig.focal_px);
  EXPECT_DOUBLE_EQ(back->rig.baseline_m, result->rig.rig.baseline_m);
  EXPECT_DOUBLE_EQ(back->rig.cx, result->rig.rig.cx);
  EXPECT_EQ(back->rig.image_width, truth.image_width);
  ASSERT_TRUE(back->model);
  EXPECT_TRUE(back->model->canRectify());
  EXPECT_EQ(cv::norm(back->model->P2, result->rig.model->P2), 0.0);
  ASSERT_TRUE(back->rms_px);
  EXPECT_DOUBLE_EQ(*back->rms_px, result->rms_px);
}

}  // namespace
}  // namespace nbv::calib
