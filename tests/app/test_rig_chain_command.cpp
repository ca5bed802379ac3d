// `nbv rig` and `nbv detect` on the inputs of issue 30, end to end: a Kalibr chain of three
// cameras says which pair it uses and takes `--cams`; a fisheye rig takes `--fov` and refuses a
// field of view a pinhole image cannot hold, naming the option; the same image given for both
// eyes says that every tag was rejected for its zero disparity, not that no tag was found.
#include <gtest/gtest.h>

#include "app/cli_fixture.hpp"
#include "io/rig_fixtures.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv_test/data.hpp"

namespace nbv::testing {
namespace {

// Kalibr's layout: three pinhole cameras 8 cm apart, each linked to the one before.
std::string threeCameraChain(const std::string& model, const std::string& coeffs) {
  std::string s;
  for (int i = 0; i < 3; ++i) {
    s += "cam" + std::to_string(i) + ":\n";
    if (i > 0)
      s += "  T_cn_cnm1:\n  - [1.0, 0.0, 0.0, -0.08]\n  - [0.0, 1.0, 0.0, 0.0]\n"
           "  - [0.0, 0.0, 1.0, 0.0]\n  - [0.0, 0.0, 0.0, 1.0]\n";
    s += "  camera_model: pinhole\n  distortion_coeffs: " + coeffs +
         "\n  distortion_model: " + model +
         "\n  intrinsics: [300.0, 300.0, 319.5, 239.5]\n  resolution: [640, 480]\n  rostopic: "
         "/cam" +
         std::to_string(i) + "/image_raw\n";
  }
  return s;
}

TEST(RigChainCommand, ThreeCamerasSayWhichPairAndTakeCams) {
  TempDir dir("rigchain");
  const std::string chain = dir / "camchain.yaml";
  test::write(chain, threeCameraChain("radtan", "[0.0, 0.0, 0.0, 0.0]"));
  CommandResult r = runNbv("rig '" + chain + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cameras: cam0 (left) and cam1 (right) of 3"), std::string::npos) << r.out;
  EXPECT_NE(r.err.find("the camchain has 3 cameras: cam0 and cam1 are used"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(--cams I,J)"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("baseline: 0.080000 m"), std::string::npos) << r.out;
  r = runNbv("rig '" + chain + "' --cams 0,2", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("cameras: cam0 (left) and cam2 (right) of 3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("baseline: 0.160000 m"), std::string::npos) << r.out;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  r = runNbv("rig '" + chain + "' --cams 2", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--cams: expected two different camera numbers I,J"), std::string::npos)
      << r.err;
  r = runNbv("rig '" + chain + "' --cams 0,5", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("cameras 0,5"), std::string::npos) << r.err;
}

TEST(RigChainCommand, FisheyeRigTakesFovAndRefusesWhatAPinholeCannotHold) {
  TempDir dir("rigfov");
  const std::string chain = dir / "camchain.yaml";
  test::write(chain, threeCameraChain("equidistant", "[0.003, 0.0007, -0.002, 0.0002]"));
  CommandResult r = runNbv("rig '" + chain + "' --cams 0,1", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rectified focal length: 300.0000 px"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fisheye rectification: focal length 300 px"), std::string::npos) << r.out;
  r = runNbv("rig '" + chain + "' --cams 0,1 --fov 90 --out '" + (dir / "rig.yaml") + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rectified focal length: 320.0000 px"), std::string::npos) << r.out;
  std::string why;
  const auto back = loadRigFile(dir / "rig.yaml", &why);
  ASSERT_TRUE(back) << why;
  EXPECT_NEAR(back->rig.focal_px, 320.0, 1e-9);
  r = runNbv("rig '" + chain + "' --cams 0,1 --fov 170", dir);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("more than a pinhole image can hold (at most 150 deg)"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(--fov DEG)"), std::string::npos) << r.err;
}

TEST(RigChainCommand, TheSameImageForBothEyesSaysEveryTagWasRejected) {
  TempDir dir("sameimage");
  std::string why;
  const auto scene = loadScene(test::defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  RigFile rf;
  rf.rig = scene->rig;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", rf, &why)) << why;
  CommandResult r = runNbv(
      "render --scene '" + test::defaultScenePath() + "' --out '" + (dir / "img") + "'", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string left = dir / "img/left.png";
  r = runNbv("detect '" + left + "' '" + left + "' --rig '" + (dir / "rig.yaml") + "'", dir);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.err.find("no tag found in both images"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("every tag rejected"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("non_positive_disparity"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("the two images are identical"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace nbv::testing
