// `nbv rig` end to end: each supported format of EuRoC MH_01's calibration prints the rig and
// writes nbv's rig file; `--rig A,B` and `--rig DIR` are taken where a rig is read; refusals name
// the problem with a non-zero exit.
#include <gtest/gtest.h>

#include "app/cli_fixture.hpp"
#include "io/rig_fixtures.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"

namespace nbv::testing {
namespace {

// A number printed after `label` ("baseline: 0.110078 m").
double printed(const std::string& out, const std::string& label) {
  const size_t at = out.find(label + ": ");
  if (at == std::string::npos) return std::nan("");
  const char* start = out.c_str() + at + label.size() + 2;
  char* end = nullptr;
  const double v = std::strtod(start, &end);
  return end == start ? std::nan("") : v;
}

struct Case {
  std::string name, args, format;
};

std::vector<Case> writeAllFormats(const TempDir& tmp) {
  const std::string d = tmp.path().string();
  test::writeEurocSensors(d + "/euroc");
  test::write(d + "/camchain.yaml", test::kalibrCamchain());
  const auto e = test::eurocCv();
  test::write(d + "/ros/left.yaml", test::rosCameraInfo(0, e));
  test::write(d + "/ros/right.yaml", test::rosCameraInfo(1, e));
  test::write(d + "/orb2.yaml", test::orbSlam2Settings(e));
  test::write(d + "/orb3.yaml", test::orbSlam3Settings());
  test::writeStereoCalib(d + "/stereo_calib", e, 0.025);
  return {{"euroc", d + "/euroc/mav0/cam0/sensor.yaml " + d + "/euroc/mav0/cam1/sensor.yaml",
           "EuRoC sensor.yaml pair"},
          {"kalibr", d + "/camchain.yaml", "Kalibr camchain"},
          {"ros", d + "/ros/left.yaml " + d + "/ros/right.yaml", "ROS camera_info pair"},
          {"orb2", d + "/orb2.yaml", "ORB-SLAM2 stereo settings"},
          {"orb3", d + "/orb3.yaml", "ORB-SLAM3 stereo settings"},
          {"stereo_calib", d + "/stereo_calib --size 752x480 --square 0.025",
           "OpenCV stereo_calib intrinsics/extrinsics"}};
}

TEST(RigCommand, EveryFormatOfTheEurocCalibrationPrintsAndWritesTheRig) {
  TempDir tmp;
  for (const Case& c : writeAllFormats(tmp)) {
    const std::string out = tmp / (c.name + "_rig.yaml");
    const CommandResult r = runNbv("rig " + c.args + " --out " + out, tmp);
    ASSERT_EQ(r.exit_code, 0) << c.name << ": " << r.err;
    EXPECT_NE(r.out.find("format: " + c.format), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("image: 752x480"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("distortion model: radtan"), std::string::npos) << r.out;
    const double b = printed(r.out, "baseline");
    EXPECT_NEAR(b / 0.1101, 1.0, 0.005) << c.name << ": " << r.out;
    EXPECT_NEAR(b, test::eurocBaseline(), 1e-6) << c.name;
    EXPECT_NEAR(printed(r.out, "rectified focal length") / test::kOrbSlam2EurocFx, 1.0, 0.01)
        << c.name << ": " << r.out;
    EXPECT_GT(printed(r.out, "rotation between the cameras"), 0.5) << r.out;
    EXPECT_NE(r.out.find("wrote " + out), std::string::npos) << r.out;
    // The written file is nbv's rig file, read back to the same values and model.
    std::string why;
    const auto rf = loadRigFile(out, &why);
    ASSERT_TRUE(rf) << c.name << ": " << why;
    EXPECT_NEAR(rf->rig.baseline_m, b, 1e-6);
    EXPECT_EQ(rf->rig.image_width, 752);
    ASSERT_TRUE(rf->model);
    EXPECT_TRUE(rf->model->canRectify());
    EXPECT_TRUE(isNbvRigFile(out));
  }
}

TEST(RigCommand, PairsAndFoldersAreTakenWhereverARigIsRead) {
  TempDir tmp;
  writeAllFormats(tmp);
  const std::string d = tmp.path().string();
  for (const std::string& rig :
       {d + "/euroc/mav0/cam0/sensor.yaml," + d + "/euroc/mav0/cam1/sensor.yaml", d + "/euroc",
        d + "/ros"}) {
    const CommandResult r = runNbv("simulate --trials 1 --iterations 20 --methods straight --rig " +
                                       rig + " --force --out " + d + "/sim",
                                   tmp);
    EXPECT_EQ(r.exit_code, 0) << rig << ": " << r.err;
  }
}

TEST(RigCommand, RefusalsNameTheProblem) {
  TempDir tmp;
  writeAllFormats(tmp);
  const std::string d = tmp.path().string();
  test::write(d + "/other.yaml", "camera:\n  focal: 500\n");
  CommandResult r = runNbv("rig " + d + "/other.yaml", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("not a rig file of any supported format"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Kalibr camchain"), std::string::npos) << r.err;
  r = runNbv("rig " + d + "/stereo_calib --square 0.025", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("hold no image size"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("give the image size (--size WxH)"), std::string::npos) << r.err;
  r = runNbv("rig " + d + "/stereo_calib --size 752x480", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("outside 1 mm .. 2 m"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("square size in metres (--square)"), std::string::npos) << r.err;
  r = runNbv("rig " + d + "/stereo_calib --size 752by480", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--size: expected WxH"), std::string::npos) << r.err;
  test::write(d + "/fov.yaml", test::kalibrCamchain("fov"));
  r = runNbv("rig " + d + "/fov.yaml", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("unknown distortion model 'fov'"), std::string::npos) << r.err;
  // run's --rig says the same.
  r = runNbv("run --steps 1 --rig " + d + "/fov.yaml --out " + d + "/run", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("unknown distortion model 'fov'"), std::string::npos) << r.err;
}

TEST(RigCommand, KalibrResultsBecomeTheRigFilesCalibrationSd) {
  // A Kalibr camchain with its results-cam.txt (the deviations Kalibr prints beside it): the
  // written rig file carries them as calibration_sd; a malformed one is refused naming it.
  TempDir tmp;
  const std::string d = tmp.path().string();
  test::write(d + "/camchain.yaml", test::kalibrCamchain());
  const std::string results = R"(Calibration results
====================
Camera-system parameters:
cam0 (/cam0/image_raw):
    distortion: [-0.28 0.07 0.0002 0.00002] +- [0.002 0.003 0.0001 0.0001]
    projection: [458.6 457.3 367.2 248.4] +- [0.4586 0.3 0.31 0.42]
cam1 (/cam1/image_raw):
    distortion: [-0.28 0.07 -0.0001 -0.00003] +- [0.001 0.003 0.0001 0.0001]
    projection: [457.6 456.1 379.9 255.2] +- [0.1 0.1 0.25 0.5]
baseline T_1_0:
    q: [-0.007 0.0018 -0.0004 0.99997] +- [0.0002 0.0004 0.00005]
    t: [-0.110 0.0004 -0.0008] +- [0.00011 0.0002 0.0003]
)";
  test::write(d + "/results-cam.txt", results);
  const std::string out = tmp / "rig.yaml";
  CommandResult r = runNbv(
      "rig " + d + "/camchain.yaml --kalibr-results " + d + "/results-cam.txt --out " + out, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("calibration_sd (" + d + "/results-cam.txt): baseline 0.1"),
            std::string::npos)
      << r.out;
  EXPECT_EQ(r.err.find("another calibration"), std::string::npos) << r.err;
  std::string why;
  const auto rf = loadRigFile(out, &why);
  ASSERT_TRUE(rf) << why;
  ASSERT_TRUE(rf->calibration_sd.has_value());
  EXPECT_NEAR(rf->calibration_sd->focal_rel, 0.001, 1e-9);  // cam0's fx: 0.4586 of 458.6
  EXPECT_DOUBLE_EQ(rf->calibration_sd->principal_point_px, 0.5);
  EXPECT_NEAR(rf->calibration_sd->vertical_misalignment_px, 0.0002 * rf->rig.focal_px, 1e-9);
  EXPECT_NEAR(rf->calibration_sd->baseline_rel, 0.00011 / 0.110, 2e-5);
  // Without --kalibr-results the camchain alone has no deviations.
  r = runNbv("rig " + d + "/camchain.yaml --out " + out + "2", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out.find("calibration_sd"), std::string::npos) << r.out;
  // A malformed results file: exit 1, the file and the block named, no rig written.
  test::write(d + "/bad.txt", results.substr(0, results.find("baseline T_1_0")));
  r = runNbv("rig " + d + "/camchain.yaml --kalibr-results " + d + "/bad.txt --out " + out + "3",
             tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(d + "/bad.txt: no 'baseline T_1_0:' block"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out + "3"));
}

}  // namespace
}  // namespace nbv::testing
