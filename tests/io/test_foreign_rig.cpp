// Other tools' calibration files (readRig): EuRoC sensor.yaml pair, Kalibr camchain, ROS
// camera_info pair, ORB-SLAM2/3 settings, OpenCV stereo_calib, nbv's own rig file; each with
// EuRoC MH_01's published calibration, checked against values computed here, and each refusal.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "io/io_test_util.hpp"
#include "io/rig_fixtures.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rectify.hpp"

namespace nbv {
namespace {

using test::TempDir;

// Kannala-Brandt (equidistant) coefficients k1..k4 for the EuRoC cameras' intrinsics: a
// synthetic fisheye rig (EuRoC has none).
const double kEquidistant0[4] = {0.0034823894, 0.0007150348, -0.0020532361, 0.0002029367};
const double kEquidistant1[4] = {0.0034003170, 0.0010137505, -0.0021830628, 0.0003223368};

// Points in front of camera 0 (its frame, metres), spread over the common view.
std::vector<cv::Point3d> scenePoints() {
  std::vector<cv::Point3d> pts;
  for (double z : {1.5, 3.0, 6.0})
    for (double x : {-0.35, 0.0, 0.35})
      for (double y : {-0.2, 0.15}) pts.emplace_back(x * z, y * z, z);
  return pts;
}

// Projects points with the truth model (K, D, R, T of x1 = R x0 + T), maps them through the
// rectification the reader built, triangulates with the rectified rig and compares the distance
// from camera 0 (which the rectifying rotation R1 preserves): this checks f, b, cx, cy and R1/R2
// together against the calibration itself.
void expectTriangulatesTruth(const RigFile& rf, const test::EurocCv& truth, bool fisheye,
                             double rel_tol) {
  ASSERT_TRUE(rf.model);
  std::string why;
  const auto rect = Rectifier::create(*rf.model, rf.model->image_size, &why);
  ASSERT_TRUE(rect) << why;
  const StereoRig& rig = rf.rig;
  const auto pts = scenePoints();
  std::vector<cv::Point3d> pts1;
  const cv::Matx33d R(truth.R);
  const cv::Vec3d T(truth.T);
  for (const auto& p : pts) {
    const cv::Vec3d q = R * cv::Vec3d(p.x, p.y, p.z) + T;
    pts1.emplace_back(q[0], q[1], q[2]);
  }
  std::vector<cv::Point2d> raw0, raw1;
  const cv::Vec3d zero(0, 0, 0);
  if (fisheye) {
    cv::fisheye::projectPoints(pts, raw0, zero, zero, truth.K1, truth.D1);
    cv::fisheye::projectPoints(pts1, raw1, zero, zero, truth.K2, truth.D2);
  } else {
    cv::projectPoints(pts, zero, zero, truth.K1, truth.D1, raw0);
    cv::projectPoints(pts1, zero, zero, truth.K2, truth.D2, raw1);
  }
  for (size_t i = 0; i < pts.size(); ++i) {
    // OpenCV pixel convention to nbv's (+0.5).
    const cv::Point2d l = rect->rawToRectified(Eye::Left, raw0[i] + cv::Point2d(0.5, 0.5));
    const cv::Point2d r = rect->rawToRectified(Eye::Right, raw1[i] + cv::Point2d(0.5, 0.5));
    EXPECT_NEAR(l.y, r.y, 0.02) << "rows differ after rectification, point " << i;
    const double d = l.x - r.x;
    ASSERT_GT(d, 0.0);
    const double z = rig.focal_px * rig.baseline_m / d;
    const cv::Vec3d p((l.x - rig.cx) * z / rig.focal_px, (l.y - rig.cy) * z / rig.focal_px, z);
    const double truth_dist = cv::norm(cv::Vec3d(pts[i].x, pts[i].y, pts[i].z));
    EXPECT_NEAR(cv::norm(p) / truth_dist, 1.0, rel_tol) << "point " << i;
  }
}

// EuRoC: b within 0.5% of 0.1101 m and of |c1 - c0| from T_BS; the image 752x480; f near
// ORB-SLAM2's published rectification of the same calibration.
void expectEuroc(const RigFile& rf, const std::string& what) {
  const double b = test::eurocBaseline();
  EXPECT_NEAR(b, 0.1101, 0.0005);  // the fixture's T_BS give EuRoC's known baseline
  // ... and the one ORB-SLAM2's published EuRoC settings imply (bf / fx), to 1e-9 m.
  EXPECT_NEAR(b, test::kOrbSlam2EurocBf / test::kOrbSlam2EurocFx, 1e-9);
  EXPECT_NEAR(rf.rig.baseline_m / 0.1101, 1.0, 0.005) << what;
  EXPECT_NEAR(rf.rig.baseline_m, b, 1e-6 * b) << what;
  EXPECT_EQ(rf.rig.image_width, 752) << what;
  EXPECT_EQ(rf.rig.image_height, 480) << what;
  EXPECT_NEAR(rf.rig.focal_px / test::kOrbSlam2EurocFx, 1.0, 0.01) << what;
}

TEST(ForeignRig, EurocSensorYamlPairWithAndWithoutHeader) {
  TempDir dir;
  const auto truth = test::eurocCv();
  for (bool header : {true, false}) {
    test::write(dir / "mav0/cam0/sensor.yaml", test::eurocSensorYaml(0, header));
    test::write(dir / "mav0/cam1/sensor.yaml", test::eurocSensorYaml(1, header));
    // As a pair, as either file (the partner is the sibling camera folder), as the folder.
    for (const std::string& spec :
         {dir / "mav0/cam0/sensor.yaml" + "," + dir / "mav0/cam1/sensor.yaml",
          dir / "mav0/cam0/sensor.yaml", dir / "mav0/cam1/sensor.yaml", dir.str(), dir / "mav0"}) {
      std::string why;
      RigReadInfo info;
      const auto rf = readRig(spec, {}, &info, &why);
      ASSERT_TRUE(rf) << spec << ": " << why;
      EXPECT_EQ(info.format, "EuRoC sensor.yaml pair");
      expectEuroc(*rf, spec);
      EXPECT_EQ(rf->model->distortion, DistortionModel::RadTan);
      EXPECT_NEAR(info.input_focal_px, test::kEurocIntr0[0], 1e-9);
      EXPECT_TRUE(info.warnings.empty()) << info.warnings.front();
      // loadRigFile (what run, replay and simulate read) takes the same specs.
      const auto same = loadRigFile(spec, &why);
      ASSERT_TRUE(same) << why;
      EXPECT_DOUBLE_EQ(same->rig.baseline_m, rf->rig.baseline_m);
    }
  }
  std::string why;
  const auto rf = readRig(dir.str(), {}, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  expectTriangulatesTruth(*rf, truth, false, 1e-4);
  // The rotation between the cameras, from T_C1C0's rotation computed here.
  RigReadInfo info;
  readRig(dir.str(), {}, &info, &why);
  const Eigen::Matrix3d R = test::eurocT10().block<3, 3>(0, 0);
  const double angle = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / kPi;
  EXPECT_NEAR(info.rotation_deg, angle, 1e-6);
  EXPECT_GT(angle, 0.5);
}

TEST(ForeignRig, KalibrCamchainRadtan) {
  TempDir dir;
  test::write(dir / "camchain.yaml", test::kalibrCamchain());
  std::string why;
  RigReadInfo info;
  const auto rf = readRig(dir / "camchain.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_EQ(info.format, "Kalibr camchain");
  expectEuroc(*rf, "camchain");
  expectTriangulatesTruth(*rf, test::eurocCv(), false, 1e-4);
  // A folder with one camchain*.yaml.
  EXPECT_TRUE(readRig(dir.str(), {}, nullptr, &why)) << why;
}

TEST(ForeignRig, KalibrCamchainEquidistantUsesTheFisheyeModel) {
  // An equidistant calibration: EuRoC's intrinsics and extrinsics, kEquidistant coefficients.
  const double* k0 = kEquidistant0;
  const double* k1 = kEquidistant1;
  TempDir dir;
  test::write(dir / "camchain.yaml", test::kalibrCamchain("equidistant", k0, k1));
  std::string why;
  const auto rf = readRig(dir / "camchain.yaml", {}, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  ASSERT_TRUE(rf->model);
  EXPECT_EQ(rf->model->distortion, DistortionModel::Equidistant);
  EXPECT_NEAR(rf->rig.baseline_m, test::eurocBaseline(), 1e-6);
  test::EurocCv truth = test::eurocCv();
  truth.D1 = cv::Mat(1, 4, CV_64F, const_cast<double*>(k0)).clone();
  truth.D2 = cv::Mat(1, 4, CV_64F, const_cast<double*>(k1)).clone();
  expectTriangulatesTruth(*rf, truth, true, 1e-4);
  // The rectification maps (cv::fisheye's) move a raw image's dot to where rawToRectified says.
  {
    const auto rect = Rectifier::create(*rf->model, rf->model->image_size, &why);
    ASSERT_TRUE(rect) << why;
    std::vector<cv::Point2d> raw;
    const std::vector<cv::Point3d> pt{cv::Point3d(0.3, -0.2, 2.0)};
    cv::fisheye::projectPoints(pt, raw, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), truth.K1, truth.D1);
    cv::Mat left(rf->model->image_size, CV_32FC1, cv::Scalar(0)), out_l, out_r;
    cv::circle(left, cv::Point(cvRound(raw[0].x), cvRound(raw[0].y)), 2, cv::Scalar(1.0),
               cv::FILLED);
    cv::GaussianBlur(left, left, cv::Size(0, 0), 2.0);
    rect->rectify(left, left, &out_l, &out_r);
    cv::Point peak;
    cv::minMaxLoc(out_l, nullptr, nullptr, nullptr, &peak);
    const cv::Point2d expected = rect->rawToRectified(
        Eye::Left, cv::Point2d(cvRound(raw[0].x), cvRound(raw[0].y)) + cv::Point2d(0.5, 0.5));
    EXPECT_NEAR(peak.x + 0.5, expected.x, 1.0);
    EXPECT_NEAR(peak.y + 0.5, expected.y, 1.0);
  }
  // The model survives nbv's rig file.
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", *rf, &why)) << why;
  const auto back = loadRigFile(dir / "rig.yaml", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_TRUE(back->model);
  EXPECT_EQ(back->model->distortion, DistortionModel::Equidistant);
  expectTriangulatesTruth(*back, truth, true, 1e-4);
}

TEST(ForeignRig, OrbSlam3KannalaBrandt8UsesTheFisheyeModel) {
  TempDir dir;
  test::write(dir / "orb3.yaml",
              test::orbSlam3Settings("KannalaBrandt8", kEquidistant0, kEquidistant1));
  std::string why;
  const auto rf = readRig(dir / "orb3.yaml", {}, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  ASSERT_TRUE(rf->model);
  EXPECT_EQ(rf->model->distortion, DistortionModel::Equidistant);
  EXPECT_NEAR(rf->rig.baseline_m, test::eurocBaseline(), 1e-6);
  test::EurocCv truth = test::eurocCv();
  truth.D1 = cv::Mat(1, 4, CV_64F, const_cast<double*>(kEquidistant0)).clone();
  truth.D2 = cv::Mat(1, 4, CV_64F, const_cast<double*>(kEquidistant1)).clone();
  expectTriangulatesTruth(*rf, truth, true, 1e-4);
}

TEST(ForeignRig, RosCameraInfoPair) {
  TempDir dir;
  const auto e = test::eurocCv();
  test::write(dir / "left.yaml", test::rosCameraInfo(0, e));
  test::write(dir / "right.yaml", test::rosCameraInfo(1, e));
  for (const std::string& spec : {dir / "left.yaml" + "," + dir / "right.yaml", dir / "left.yaml",
                                  dir / "right.yaml", dir.str()}) {
    std::string why;
    RigReadInfo info;
    const auto rf = readRig(spec, {}, &info, &why);
    ASSERT_TRUE(rf) << spec << ": " << why;
    EXPECT_EQ(info.format, "ROS camera_info pair");
    // The rectification is the file's: f = P1(0,0), b = -Tx / f with Tx = P2(0,3).
    EXPECT_NEAR(rf->rig.focal_px, e.P1.at<double>(0, 0), 1e-9);
    EXPECT_NEAR(rf->rig.baseline_m, -e.P2.at<double>(0, 3) / e.P2.at<double>(0, 0), 1e-12);
    expectEuroc(*rf, spec);
  }
  std::string why;
  const auto rf = readRig(dir.str(), {}, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  expectTriangulatesTruth(*rf, e, false, 1e-4);
  // The extrinsics implied by the rectification are the calibration's.
  EXPECT_LT(cv::norm(rf->model->R, e.R), 1e-9);
  EXPECT_LT(cv::norm(rf->model->T, e.T), 1e-9);
  // Right before left is refused with the fix.
  EXPECT_FALSE(readRig(dir / "right.yaml" + "," + dir / "left.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("give the left camera first"), std::string::npos) << why;
}

TEST(ForeignRig, OrbSlam2Settings) {
  TempDir dir;
  const auto e = test::eurocCv();
  test::write(dir / "EuRoC.yaml", test::orbSlam2Settings(e));
  std::string why;
  RigReadInfo info;
  const auto rf = readRig(dir / "EuRoC.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_EQ(info.format, "ORB-SLAM2 stereo settings");
  expectEuroc(*rf, "ORB-SLAM2");
  EXPECT_NEAR(rf->rig.baseline_m * rf->rig.focal_px, -e.P2.at<double>(0, 3), 1e-9);  // Camera.bf
  EXPECT_TRUE(info.warnings.empty());
  expectTriangulatesTruth(*rf, e, false, 1e-4);
}

TEST(ForeignRig, OrbSlam2RectifiedOnlySettings) {
  // Settings for already rectified images (no LEFT./RIGHT.): f = Camera.fx, b = Camera.bf / fx.
  TempDir dir;
  test::write(dir / "KITTI.yaml",
              "%YAML:1.0\nCamera.fx: 718.856\nCamera.fy: 718.856\nCamera.cx: 607.1928\n"
              "Camera.cy: 185.2157\nCamera.width: 1241\nCamera.height: 376\nCamera.bf: 386.1448\n");
  std::string why;
  const auto rf = readRig(dir / "KITTI.yaml", {}, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_NEAR(rf->rig.focal_px, 718.856, 1e-9);
  EXPECT_NEAR(rf->rig.baseline_m, 386.1448 / 718.856, 1e-12);
  EXPECT_NEAR(rf->rig.cx, 607.1928 + 0.5, 1e-9);
  EXPECT_EQ(rf->rig.image_width, 1241);
}

TEST(ForeignRig, OrbSlam3Settings) {
  TempDir dir;
  test::write(dir / "EuRoC.yaml", test::orbSlam3Settings());
  std::string why;
  RigReadInfo info;
  const auto rf = readRig(dir / "EuRoC.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_EQ(info.format, "ORB-SLAM3 stereo settings");
  expectEuroc(*rf, "ORB-SLAM3");
  expectTriangulatesTruth(*rf, test::eurocCv(), false, 1e-4);
}

TEST(ForeignRig, StereoCalibNeedsAnImageSizeAndTheSquareSize) {
  TempDir dir;
  const auto e = test::eurocCv();
  const double square_m = 0.025;  // T in squares: b = 4.4 squares
  test::writeStereoCalib(dir.str(), e, square_m);
  std::string why;
  // No image size in the files: refused, never guessed from cx.
  EXPECT_FALSE(readRig(dir.str(), {}, nullptr, &why));
  EXPECT_NE(why.find("no image size"), std::string::npos) << why;
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(752, 480)); };
  // The size given, but T in squares: 4.4 is outside 1 mm .. 2 m.
  EXPECT_FALSE(readRig(dir.str(), o, nullptr, &why));
  EXPECT_NE(why.find("outside 1 mm .. 2 m"), std::string::npos) << why;
  // The remedy in terms of the value: the app names its option (test_rig_command).
  EXPECT_NE(why.find(kRigNeedsSquareSize), std::string::npos) << why;
  EXPECT_EQ(why.find("--"), std::string::npos) << why;
  o.square_m = square_m;
  for (const std::string& spec : {dir.str(), dir / "intrinsics.yml", dir / "extrinsics.yml",
                                  dir / "extrinsics.yml" + "," + dir / "intrinsics.yml"}) {
    RigReadInfo info;
    const auto rf = readRig(spec, o, &info, &why);
    ASSERT_TRUE(rf) << spec << ": " << why;
    EXPECT_EQ(info.format, "OpenCV stereo_calib intrinsics/extrinsics");
    expectEuroc(*rf, spec);
  }
  const auto rf = readRig(dir.str(), o, nullptr, &why);
  ASSERT_TRUE(rf);
  expectTriangulatesTruth(*rf, e, false, 1e-4);
}

TEST(ForeignRig, BaselineUnitsScaleAFileInMillimetres) {
  TempDir dir;
  test::write(dir / "cam0/sensor.yaml", test::eurocSensorYaml(0, true, 1000.0));
  test::write(dir / "cam1/sensor.yaml", test::eurocSensorYaml(1, true, 1000.0));
  std::string why;
  EXPECT_FALSE(readRig(dir.str(), {}, nullptr, &why));
  EXPECT_NE(why.find("baseline 110.078"), std::string::npos) << why;
  EXPECT_NE(why.find("is outside 1 mm .. 2 m"), std::string::npos) << why;
  EXPECT_NE(why.find(kRigNeedsUnit), std::string::npos) << why;
  EXPECT_EQ(why.find("--"), std::string::npos) << why;
  RigReadOptions o;
  o.baseline_units_m = 1e-3;
  const auto rf = readRig(dir.str(), o, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  expectEuroc(*rf, "millimetres");
}

TEST(ForeignRig, RectifiedFocalFarFromTheInputIsReported) {
  TempDir dir;
  auto e = test::eurocCv();
  e.P1(cv::Rect(0, 0, 3, 2)) *= 1.5;  // f' = 1.5 f (a projection zoomed in)
  e.P2(cv::Rect(0, 0, 3, 2)) *= 1.5;
  e.P2.at<double>(0, 3) *= 1.5;  // same baseline
  test::write(dir / "left.yaml", test::rosCameraInfo(0, e));
  test::write(dir / "right.yaml", test::rosCameraInfo(1, e));
  std::string why;
  RigReadInfo info;
  ASSERT_TRUE(readRig(dir.str(), {}, &info, &why)) << why;
  ASSERT_EQ(info.warnings.size(), 1u);
  EXPECT_NE(info.warnings[0].find("differs from the input's 458.654 px by more than 20%"),
            std::string::npos)
      << info.warnings[0];
}

TEST(ForeignRig, UnknownFormatIsRefusedListingTheSupportedOnes) {
  TempDir dir;
  test::write(dir / "calib.yaml", "camera:\n  focal: 500\n");
  std::string why;
  EXPECT_FALSE(readRig(dir / "calib.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("calib.yaml: not a rig file of any supported format"), std::string::npos)
      << why;
  for (const char* name : {"EuRoC sensor.yaml", "Kalibr camchain", "ROS camera_info", "ORB-SLAM2",
                           "ORB-SLAM3", "stereo_calib", "nbv rig file"})
    EXPECT_NE(why.find(name), std::string::npos) << name << " not listed: " << why;
  // loadRigFile says the same.
  EXPECT_FALSE(loadRigFile(dir / "calib.yaml", &why));
  EXPECT_NE(why.find("supported"), std::string::npos) << why;
  // Not YAML at all; not a map; an empty folder; a bad pair.
  test::write(dir / "bad.yaml", "a: [1, 2\n");
  EXPECT_FALSE(readRig(dir / "bad.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("bad.yaml: corrupt YAML"), std::string::npos) << why;
  test::write(dir / "list.yaml", "- 1\n- 2\n");
  EXPECT_FALSE(readRig(dir / "list.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("not a YAML map"), std::string::npos) << why;
  std::filesystem::create_directories(dir / "empty");
  EXPECT_FALSE(readRig(dir / "empty", {}, nullptr, &why));
  EXPECT_NE(why.find("folder without a rig"), std::string::npos) << why;
  EXPECT_FALSE(readRig(dir / "calib.yaml" + "," + dir / "calib.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("not a supported pair"), std::string::npos) << why;
  test::write(dir / "huge.yaml", "a: 1\n");
  std::filesystem::resize_file(dir / "huge.yaml", 17u << 20);  // sparse
  EXPECT_FALSE(readRig(dir / "huge.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("huge.yaml: too large for a rig file"), std::string::npos) << why;
  EXPECT_FALSE(readRig(dir / "nothing.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("nothing.yaml: cannot open rig file"), std::string::npos) << why;
}

TEST(ForeignRig, UnknownDistortionModelIsRefusedByName) {
  TempDir dir;
  test::write(dir / "camchain.yaml", test::kalibrCamchain("fov"));
  std::string why;
  EXPECT_FALSE(readRig(dir / "camchain.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("unknown distortion model 'fov'"), std::string::npos) << why;
  test::write(dir / "cam0/sensor.yaml", test::eurocSensorYaml(0, true, 1.0, "omni-radtan"));
  test::write(dir / "cam1/sensor.yaml", test::eurocSensorYaml(1));
  EXPECT_FALSE(readRig(dir / "cam0/sensor.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("unknown distortion model 'omni-radtan'"), std::string::npos) << why;
  const auto e = test::eurocCv();
  test::write(dir / "left.yaml", test::rosCameraInfo(0, e, "weird_poly"));
  test::write(dir / "right.yaml", test::rosCameraInfo(1, e));
  EXPECT_FALSE(readRig(dir / "left.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("unknown distortion model 'weird_poly'"), std::string::npos) << why;
  std::string orb3 = test::orbSlam3Settings();
  orb3.replace(orb3.find("PinHole"), 7, "Omni");
  test::write(dir / "orb3.yaml", orb3);
  EXPECT_FALSE(readRig(dir / "orb3.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("unknown Camera.type 'Omni'"), std::string::npos) << why;
  // nbv's own rig file.
  test::write(dir / "good.yaml", test::kalibrCamchain());
  const auto rf = readRig(dir / "good.yaml", {}, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", *rf, &why)) << why;
  std::string text = test::readText(dir / "rig.yaml");
  const size_t at = text.find("distortion_model: radtan");
  ASSERT_NE(at, std::string::npos) << text;
  text.replace(at, 24, "distortion_model: spline");
  test::write(dir / "rig.yaml", text);
  EXPECT_FALSE(loadRigFile(dir / "rig.yaml", &why));
  EXPECT_NE(why.find("unknown distortion_model 'spline'"), std::string::npos) << why;
}

TEST(ForeignRig, MissingKeysAndPartnersAreNamed) {
  TempDir dir;
  std::string chain = test::kalibrCamchain();
  chain.replace(chain.find("  intrinsics:"), 13, "  intrinsicz:");
  test::write(dir / "camchain.yaml", chain);
  std::string why;
  EXPECT_FALSE(readRig(dir / "camchain.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("missing or non-numeric key 'cam0.intrinsics'"), std::string::npos) << why;
  test::write(dir / "solo/cam0/sensor.yaml", test::eurocSensorYaml(0));
  EXPECT_FALSE(readRig(dir / "solo/cam0/sensor.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("describes one camera"), std::string::npos) << why;
  test::write(dir / "ros/left.yaml", test::rosCameraInfo(0, test::eurocCv()));
  EXPECT_FALSE(readRig(dir / "ros/left.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find(std::string(kRigNeedsBothFiles) + ": left.yaml,right.yaml"), std::string::npos)
      << why;
  test::write(dir / "a.yaml", test::eurocSensorYaml(0));
  EXPECT_FALSE(readRig(dir / "a.yaml" + "," + dir / "b.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("b.yaml: cannot open rig file"), std::string::npos) << why;
}

}  // namespace
}  // namespace nbv
