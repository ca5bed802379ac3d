// Kalibr's results-cam.txt (nbv/io/kalibr_results.hpp): its deviations read as Kalibr prints
// them (tab or space indented, numpy arrays wrapped over lines, pinhole or double-sphere
// projection), mapped onto the rectified rig as nbv calibrate maps its own fit, and malformed
// files refused naming the file and the block.
#include <gtest/gtest.h>

#include <cmath>

#include "nbv/io/kalibr_results.hpp"
#include "nbv_test/temp_dir.hpp"

using namespace nbv;
using nbv::test::TempDir;
using nbv::test::writeText;

namespace {

// Two cameras as kalibr_calibrate_cameras prints them (values invented, layout Kalibr's). cam1's
// distortion wraps onto a second line, as numpy does past 75 characters.
const std::string kResults = R"(Calibration results 
====================
Camera-system parameters:
cam0 (/cam0/image_raw):
    type: <class 'aslam_cv.libaslam_cv_python.DistortedPinholeCameraGeometry'>
    distortion: [-0.28 0.07 0.0002 0.00002] +- [0.002 0.003 0.0001 0.0001]
    projection: [458.0 457.0 367.0 248.0] +- [0.458 0.2285 0.31 0.42]
    reprojection error: [0.000001, -0.000002] +- [0.18, 0.17]

cam1 (/cam1/image_raw):
    type: <class 'aslam_cv.libaslam_cv_python.DistortedPinholeCameraGeometry'>
    distortion: [-0.28 0.07 -0.0001 -0.00003] +- [0.001
 0.003 0.0001 0.0001]
    projection: [457.0 456.0 379.0 255.0] +- [0.1 0.1 0.25 0.5]
    reprojection error: [0.000001, 0.000002] +- [0.18, 0.18]

baseline T_1_0:
    q: [-0.007 0.0018 -0.0004 0.99997] +- [0.0002 0.0004 0.00005]
    t: [-0.110 0.0004 -0.0008] +- [0.00011 0.0002 0.0003]



Target configuration
====================
)";

}  // namespace

TEST(KalibrResults, ReadsTheDeviationsOfThePair) {
  std::string why;
  const auto d = parseKalibrResults(kResults, "r.txt", {}, &why);
  ASSERT_TRUE(d.has_value()) << why;
  EXPECT_DOUBLE_EQ(d->eyes[0].fx, 458.0);
  EXPECT_DOUBLE_EQ(d->eyes[0].sd_fx, 0.458);
  EXPECT_DOUBLE_EQ(d->eyes[0].sd_cy, 0.42);
  EXPECT_DOUBLE_EQ(d->eyes[0].sd_k1, 0.002);
  EXPECT_DOUBLE_EQ(d->eyes[1].sd_k1, 0.001);  // the wrapped array
  EXPECT_DOUBLE_EQ(d->eyes[1].sd_cy, 0.5);
  EXPECT_DOUBLE_EQ(d->sd_pitch_rad, 0.0002);
  EXPECT_DOUBLE_EQ(d->sd_yaw_rad, 0.0004);
  const double norm = std::sqrt(0.110 * 0.110 + 0.0004 * 0.0004 + 0.0008 * 0.0008);
  EXPECT_NEAR(d->baseline_m, norm, 1e-12);
  EXPECT_NEAR(d->sd_baseline_m, 0.00011, 1e-6);  // t lies along x: x's deviation

  // Onto a rectified rig: the larger relative focal deviation (cam0's fx: 0.1 %), the largest
  // principal point's (0.5 px), the rotation's at the rectified focal length.
  StereoRig rect;
  rect.focal_px = 450.0;
  rect.baseline_m = norm;
  const CalibrationUncertainty u = calibrationUncertaintyOf(*d, rect);
  EXPECT_NEAR(u.focal_rel, 0.001, 1e-12);
  EXPECT_DOUBLE_EQ(u.principal_point_px, 0.5);
  EXPECT_NEAR(u.baseline_rel, 0.00011 / norm, 1e-5);
  EXPECT_NEAR(u.vertical_misalignment_px, 0.0002 * 450.0, 1e-12);
  EXPECT_NEAR(u.horizontal_misalignment_px, 0.0004 * 450.0, 1e-12);
  EXPECT_NEAR(u.residual_distortion_px, 0.002 * cornerShiftPerK1(rect), 1e-12);
  EXPECT_TRUE(u.isValid("", &why)) << why;

  // Tab-indented blocks (older Kalibr) and a double-sphere projection [xi alpha fu fv pu pv].
  std::string tabbed = kResults;
  for (std::size_t p = 0; (p = tabbed.find("\ncam", p)) != std::string::npos; p += 2)
    tabbed.replace(p, 1, "\n\t");
  const std::string from = "projection: [458.0 457.0 367.0 248.0] +- [0.458 0.2285 0.31 0.42]";
  tabbed.replace(tabbed.find(from), from.size(),
                 "projection: [-0.2 0.59 458.0 457.0 367.0 248.0] +- [0.001 0.002 0.458 0.2285 "
                 "0.31 0.42]");
  const auto t = parseKalibrResults(tabbed, "t.txt", {0, 1}, &why);
  ASSERT_TRUE(t.has_value()) << why;
  EXPECT_DOUBLE_EQ(t->eyes[0].fx, 458.0);
  EXPECT_DOUBLE_EQ(t->eyes[0].sd_cx, 0.31);
  EXPECT_DOUBLE_EQ(t->eyes[1].sd_cx, 0.25);
}

TEST(KalibrResults, LoadsAFileAndWarnsOnAnotherBaseline) {
  TempDir tmp("nbv_kalibr_results");
  writeText(tmp / "r.txt", kResults);
  StereoRig rect;
  rect.baseline_m = 0.110;
  std::string why, warning;
  ASSERT_TRUE(loadKalibrResults(tmp / "r.txt", rect, {}, &why, &warning).has_value()) << why;
  EXPECT_TRUE(warning.empty()) << warning;
  rect.baseline_m = 0.120;
  ASSERT_TRUE(loadKalibrResults(tmp / "r.txt", rect, {}, &why, &warning).has_value()) << why;
  EXPECT_NE(warning.find("another calibration"), std::string::npos) << warning;
  EXPECT_FALSE(loadKalibrResults(tmp / "missing.txt", rect, {}, &why).has_value());
  EXPECT_NE(why.find("missing.txt: cannot open"), std::string::npos) << why;
}

TEST(KalibrResults, RefusesMalformedFilesNamingTheBlock) {
  struct Case {
    std::string from, to, named;
  };
  const std::vector<Case> cases{
      {"Calibration results", "Calibration summary", "not a Kalibr results-cam.txt"},
      {"cam1 (/cam1", "camX (/cam1", "no cam1 (...) block"},
      {"+- [0.458 0.2285 0.31 0.42]", "+- [0.458 0.2285]", "cam0 (...): no readable 'projection"},
      {"+- [0.458 0.2285 0.31 0.42]", "+- [0.458 -0.2285 0.31 0.42]", "cam0 (...): no readable"},
      {"[-0.28 0.07 0.0002 0.00002] +-", "[-0.28 0.07 0.0002 0.00002]", "'distortion"},
      {"baseline T_1_0:", "baseline T_2_0:", "no 'baseline T_1_0:' block"},
      {"t: [-0.110 0.0004 -0.0008]", "t: [0 0 0]", "the translation is zero"},
      {"+- [0.0002 0.0004 0.00005]", "+- [0.0002 0.0004]", "'q: [x y z w]"},
      {"projection: [458.0 457.0", "projection: [nan 457.0", "cam0 (...): no readable"},
  };
  for (const Case& c : cases) {
    std::string text = kResults;
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.from;
    text.replace(at, c.from.size(), c.to);
    std::string why;
    EXPECT_FALSE(parseKalibrResults(text, "bad.txt", {}, &why).has_value()) << c.to;
    EXPECT_EQ(why.rfind("bad.txt: ", 0), 0u) << why;
    EXPECT_NE(why.find(c.named), std::string::npos) << c.to << ": " << why;
  }
  std::string why;
  EXPECT_FALSE(parseKalibrResults(kResults, "r.txt", {0, 2}, &why).has_value());
  EXPECT_NE(why.find("consecutive cameras"), std::string::npos) << why;
}
