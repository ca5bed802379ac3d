// The calibration files of real rigs that the EuRoC fixtures do not cover, each written here in
// its tool's layout with a rig whose truth the test knows: a fisheye (equidistant) Kalibr
// camchain with T_cam_imu only (OpenVINS ships them so), a chain of seven cameras, ORB-SLAM3's
// older KannalaBrandt8 layout (Camera2.*, Tlr), an OpenCV stereo file with K1/K2 names, a
// 180-degree lens, a toed-in pinhole pair whose rectified principal point leaves the image.
// Each is read with the right baseline, rotation and model (checked by triangulating known
// points through the rectification) or refused naming the key.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <opencv2/calib3d.hpp>

#include "io/io_test_util.hpp"
#include "io/rig_fixtures.hpp"
#include "nbv/io/fisheye_rectify.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rectify.hpp"

namespace nbv {
namespace {

using test::TempDir;

// A camera of a test rig: intrinsics fx fy cx cy (OpenCV's convention), k1..k4 (or radtan's).
struct Cam {
  double fx, fy, cx, cy;
  double d[4];
};

// A TUM-VI-like fisheye camera pair (512x512, 190 px at the centre, a 195-degree lens).
const Cam kFish0{190.978, 190.973, 254.932, 256.897, {0.00348, 0.000715, -0.00205, 0.000203}};
const Cam kFish1{190.442, 190.434, 252.597, 254.918, {0.00340, 0.00177, -0.00266, 0.000330}};
constexpr int kFishSide = 512;

// T_C1C0 (p_C1 = T p_C0) of a rig whose right camera is `b` metres to the right of the left one,
// turned by `yaw_deg` about y and 0.5 degree about x.
Eigen::Matrix4d stereoTransform(double b, double yaw_deg) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw_deg * kPi / 180.0, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(0.5 * kPi / 180.0, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  // Camera 1's centre at (b, 0.002, -0.001) in camera 0's frame: t = -R c.
  const Eigen::Vector3d c(b, 0.002, -0.001);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = R;
  T.block<3, 1>(0, 3) = -R * c;
  return T;
}

// An IMU-to-camera-0 transform of no particular meaning (the IMU looks along the camera's y).
Eigen::Matrix4d imuToCam0() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 3>(0, 0) = (Eigen::AngleAxisd(0.5 * kPi, Eigen::Vector3d::UnitX()) *
                         Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitZ()))
                            .toRotationMatrix();
  T.block<3, 1>(0, 3) = Eigen::Vector3d(0.045, -0.071, -0.044);
  return T;
}

std::string kalibrMatrix(const Eigen::Matrix4d& T) {
  std::string s;
  for (int r = 0; r < 4; ++r)
    s += "  - [" + test::num(T(r, 0)) + ", " + test::num(T(r, 1)) + ", " + test::num(T(r, 2)) +
         ", " + test::num(T(r, 3)) + "]\n";
  return s;
}

// One camera of a Kalibr camchain (its own key order: T_cam_imu, T_cn_cnm1, cam_overlaps, ...).
std::string kalibrCam(int i, const Cam& c, const std::string& model, int w, int h,
                      const Eigen::Matrix4d* T_cam_imu, const Eigen::Matrix4d* T_cn_cnm1,
                      const std::string& camera_model = "pinhole") {
  std::string s = "cam" + std::to_string(i) + ":\n";
  if (T_cam_imu) s += "  T_cam_imu:\n" + kalibrMatrix(*T_cam_imu);
  if (T_cn_cnm1) s += "  T_cn_cnm1:\n" + kalibrMatrix(*T_cn_cnm1);
  s += "  cam_overlaps: [" + std::to_string(i == 0 ? 1 : i - 1) +
       "]\n  camera_model: " + camera_model + "\n  distortion_coeffs: " + test::list(c.d, 4) +
       "\n  distortion_model: " + model + "\n  intrinsics: [" + test::num(c.fx) + ", " +
       test::num(c.fy) + ", " + test::num(c.cx) + ", " + test::num(c.cy) + "]\n  resolution: [" +
       std::to_string(w) + ", " + std::to_string(h) + "]\n  rostopic: /cam" + std::to_string(i) +
       "/image_raw\n  timeshift_cam_imu: 0.0\n";
  return s;
}

cv::Mat K(const Cam& c) {
  return (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
}
cv::Mat D(const Cam& c) {
  return cv::Mat(1, 4, CV_64F, const_cast<double*>(c.d)).clone();
}

// Projects points (camera 0's frame) with the truth (K, D of both cameras, T_C1C0), maps them
// through the rectification the reader built and triangulates them with the rectified rig: the
// distance from camera 0 (which R1 preserves) must match to rel_tol. Checks f, b, cx, cy, R1, R2
// and the model together.
void expectTriangulatesTruth(const RigFile& rf, const Cam& c0, const Cam& c1,
                             const Eigen::Matrix4d& T10, bool fisheye, double rel_tol) {
  ASSERT_TRUE(rf.model);
  std::string why;
  const auto rect = Rectifier::create(*rf.model, rf.model->image_size, &why);
  ASSERT_TRUE(rect) << why;
  const StereoRig& rig = rf.rig;
  std::vector<cv::Point3d> p0, p1;
  for (double z : {1.0, 2.5, 6.0})
    for (double x : {-0.3, 0.0, 0.3})
      for (double y : {-0.2, 0.15}) {
        const Eigen::Vector3d p(x * z, y * z, z);
        const Eigen::Vector3d q = T10.block<3, 3>(0, 0) * p + T10.block<3, 1>(0, 3);
        p0.emplace_back(p.x(), p.y(), p.z());
        p1.emplace_back(q.x(), q.y(), q.z());
      }
  std::vector<cv::Point2d> raw0, raw1;
  const cv::Vec3d zero(0, 0, 0);
  if (fisheye) {
    cv::fisheye::projectPoints(p0, raw0, zero, zero, K(c0), D(c0));
    cv::fisheye::projectPoints(p1, raw1, zero, zero, K(c1), D(c1));
  } else {
    cv::projectPoints(p0, zero, zero, K(c0), D(c0), raw0);
    cv::projectPoints(p1, zero, zero, K(c1), D(c1), raw1);
  }
  for (size_t i = 0; i < p0.size(); ++i) {
    const cv::Point2d l = rect->rawToRectified(Eye::Left, raw0[i] + cv::Point2d(0.5, 0.5));
    const cv::Point2d r = rect->rawToRectified(Eye::Right, raw1[i] + cv::Point2d(0.5, 0.5));
    EXPECT_NEAR(l.y, r.y, 0.02) << "rows differ after rectification, point " << i;
    const double d = l.x - r.x;
    ASSERT_GT(d, 0.0) << "point " << i;
    const double z = rig.focal_px * rig.baseline_m / d;
    const cv::Vec3d p((l.x - rig.cx) * z / rig.focal_px, (l.y - rig.cy) * z / rig.focal_px, z);
    EXPECT_NEAR(cv::norm(p) / cv::norm(cv::Vec3d(p0[i].x, p0[i].y, p0[i].z)), 1.0, rel_tol)
        << "point " << i;
  }
}

double angleDeg(const Eigen::Matrix4d& T) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(T.block<3, 3>(0, 0))).angle() * 180.0 / kPi;
}
double baseline(const Eigen::Matrix4d& T10) {
  return (T10.block<3, 3>(0, 0).transpose() * T10.block<3, 1>(0, 3)).norm();
}

bool has(const std::vector<std::string>& lines, const std::string& part) {
  for (const auto& l : lines)
    if (l.find(part) != std::string::npos) return true;
  return false;
}

TEST(ForeignRigFormats, KalibrFisheyeWithTCamImuOnlyGivesTheStereoTransform) {
  // OpenVINS's kalibr_imucam_chain.yaml layout: each camera's T_cam_imu, no T_cn_cnm1.
  const Eigen::Matrix4d T10 = stereoTransform(0.101, 1.5);
  const Eigen::Matrix4d Tc0 = imuToCam0(), Tc1 = T10 * Tc0;
  TempDir dir;
  test::write(dir / "kalibr_imucam_chain.yaml",
              "%YAML:1.0\n\n" +
                  kalibrCam(0, kFish0, "equidistant", kFishSide, kFishSide, &Tc0, nullptr) +
                  kalibrCam(1, kFish1, "equidistant", kFishSide, kFishSide, &Tc1, nullptr));
  std::string why;
  RigReadInfo info;
  const auto rf = readRig(dir / "kalibr_imucam_chain.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_EQ(info.format, "Kalibr camchain");
  EXPECT_EQ(rf->model->distortion, DistortionModel::Equidistant);
  EXPECT_NEAR(rf->rig.baseline_m, baseline(T10), 1e-9);
  EXPECT_NEAR(info.rotation_deg, angleDeg(T10), 1e-6);
  EXPECT_TRUE(has(info.notes, "cam1.T_cam_imu")) << "the transform's source is said";
  // The rectified focal length keeps the centre's resolution (within 10% of the raw one; here
  // it is their mean), where cv::fisheye's balance 0 gave a third of it.
  EXPECT_NEAR(rf->rig.focal_px / kFish0.fx, 1.0, 0.10);
  EXPECT_NEAR(rf->rig.focal_px, 0.25 * (kFish0.fx + kFish0.fy + kFish1.fx + kFish1.fy), 1e-9);
  EXPECT_NEAR(rf->rig.cx, 0.5 * kFishSide, 1e-9);
  EXPECT_NEAR(rf->rig.cy, 0.5 * kFishSide, 1e-9);
  expectTriangulatesTruth(*rf, kFish0, kFish1, T10, true, 1e-4);
  // The camera model as Kalibr's command line names it.
  test::write(
      dir / "b/camchain.yaml",
      kalibrCam(0, kFish0, "equidistant", kFishSide, kFishSide, &Tc0, nullptr, "pinhole-equi") +
          kalibrCam(1, kFish1, "equidistant", kFishSide, kFishSide, &Tc1, nullptr, "pinhole-equi"));
  const auto b = readRig(dir / "b", {}, nullptr, &why);
  ASSERT_TRUE(b) << why;
  EXPECT_NEAR(b->rig.baseline_m, baseline(T10), 1e-9);
}

TEST(ForeignRigFormats, KalibrWithoutAnyTransformIsRefusedNamingTheKey) {
  const Eigen::Matrix4d Tc0 = imuToCam0();
  TempDir dir;
  test::write(dir / "camchain.yaml",
              kalibrCam(0, kFish0, "equidistant", kFishSide, kFishSide, &Tc0, nullptr) +
                  kalibrCam(1, kFish1, "equidistant", kFishSide, kFishSide, nullptr, nullptr));
  std::string why;
  EXPECT_FALSE(readRig(dir / "camchain.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("'cam1.T_cn_cnm1'"), std::string::npos) << why;
  EXPECT_NE(why.find("cam1.T_cam_imu"), std::string::npos) << why;
  // Kalibr's other camera models are refused by name, never read as pinhole.
  test::write(dir / "omni.yaml",
              kalibrCam(0, kFish0, "radtan", kFishSide, kFishSide, &Tc0, nullptr, "omni") +
                  kalibrCam(1, kFish1, "radtan", kFishSide, kFishSide, &Tc0, nullptr, "omni"));
  EXPECT_FALSE(readRig(dir / "omni.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("cam0.camera_model 'omni' is not supported"), std::string::npos) << why;
}

TEST(ForeignRigFormats, ChainOfSevenCamerasSaysWhichPairAndTakesTheChosenOne) {
  // A rover's chain: seven pinhole cameras, each linked to the one before by T_cn_cnm1.
  const Cam cam{420.0, 420.0, 319.5, 239.5, {-0.05, 0.01, 0.0001, -0.0002}};
  std::vector<Eigen::Matrix4d> links(7, Eigen::Matrix4d::Identity());
  std::string text;
  for (int i = 0; i < 7; ++i) {
    links[i] = stereoTransform(0.05 + 0.01 * i, 0.3 * i);
    text += kalibrCam(i, cam, "radtan", 640, 480, nullptr, i ? &links[i] : nullptr);
  }
  TempDir dir;
  test::write(dir / "camchain.yaml", text);
  std::string why;
  RigReadInfo info;
  auto rf = readRig(dir / "camchain.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_NEAR(rf->rig.baseline_m, baseline(links[1]), 1e-9);
  EXPECT_TRUE(has(info.warnings, "7 cameras")) << "the unchosen pair is said";
  EXPECT_TRUE(has(info.warnings, kRigNeedsCams));
  EXPECT_TRUE(has(info.notes, "cam0 (left) and cam1 (right) of 7"));
  // --cams 2,3: T_C3C2 is cam3's link.
  RigReadOptions o;
  o.cams = {2, 3};
  info = {};
  rf = readRig(dir / "camchain.yaml", o, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_NEAR(rf->rig.baseline_m, baseline(links[3]), 1e-9);
  EXPECT_TRUE(info.warnings.empty());
  EXPECT_TRUE(has(info.notes, "cam2 (left) and cam3 (right) of 7"));
  expectTriangulatesTruth(*rf, cam, cam, links[3], false, 1e-4);
  // --cams 1,3: the product of cam2's and cam3's links.
  o.cams = {1, 3};
  rf = readRig(dir / "camchain.yaml", o, &info, &why);
  ASSERT_TRUE(rf) << why;
  const Eigen::Matrix4d T31 = links[3] * links[2];
  EXPECT_NEAR(rf->rig.baseline_m, baseline(T31), 1e-9);
  expectTriangulatesTruth(*rf, cam, cam, T31, false, 1e-4);
  // A camera the chain does not have.
  o.cams = {0, 9};
  EXPECT_FALSE(readRig(dir / "camchain.yaml", o, nullptr, &why));
  EXPECT_NE(why.find("cameras 0,9"), std::string::npos) << why;
  EXPECT_NE(why.find("cam0 .. cam6"), std::string::npos) << why;
  // A chosen pair of a two-camera format is refused.
  test::write(dir / "orb3.yaml", test::orbSlam3Settings());
  o.cams = {1, 2};
  EXPECT_FALSE(readRig(dir / "orb3.yaml", o, nullptr, &why));
  EXPECT_NE(why.find("describes two cameras only"), std::string::npos) << why;
}

// ORB-SLAM3's settings before version 1.0 (e.g. its Examples/Stereo/TUM_512.yaml layout):
// Camera.* is the left camera, Camera2.* the right, Tlr = T_C0C1 as a 3x4 matrix.
std::string orbSlam3OldKb8(const Eigen::Matrix4d& T10, bool with_camera2 = true,
                           bool with_size = true) {
  const Eigen::Matrix4d T01 = T10.inverse();
  std::string s = "%YAML:1.0\n\nCamera.type: \"KannalaBrandt8\"\n\n";
  for (int c = 0; c < (with_camera2 ? 2 : 1); ++c) {
    const Cam& k = c == 0 ? kFish0 : kFish1;
    const std::string p = c == 0 ? "Camera." : "Camera2.";
    s += p + "fx: " + test::num(k.fx) + "\n" + p + "fy: " + test::num(k.fy) + "\n" + p +
         "cx: " + test::num(k.cx) + "\n" + p + "cy: " + test::num(k.cy) + "\n\n";
    for (int i = 0; i < 4; ++i)
      s += p + "k" + std::to_string(i + 1) + ": " + test::num(k.d[i]) + "\n";
    s += "\n";
  }
  if (with_camera2) {
    s += "Tlr: !!opencv-matrix\n  rows: 3\n  cols: 4\n  dt: f\n  data: [";
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) s += test::num(T01(r, c)) + (r == 2 && c == 3 ? "]\n" : ", ");
  }
  s += "\nCamera.lappingBegin: 0\nCamera.lappingEnd: 511\n\n";
  if (with_size) s += "Camera.width: 512\nCamera.height: 512\n\n";
  s += "Camera.fps: 20.0\nCamera.RGB: 1\nThDepth: 40.0\nCamera.bf: " +
       test::num(kFish0.fx * baseline(T10)) + "\n";
  return s;
}

TEST(ForeignRigFormats, OrbSlam3OlderKannalaBrandt8LayoutIsAFisheyeRig) {
  const Eigen::Matrix4d T10 = stereoTransform(0.101, 2.0);
  TempDir dir;
  test::write(dir / "TUM_512.yaml", orbSlam3OldKb8(T10));
  std::string why;
  RigReadInfo info;
  const auto rf = readRig(dir / "TUM_512.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_EQ(info.format, "ORB-SLAM3 stereo settings (layout before 1.0)");
  EXPECT_EQ(rf->model->distortion, DistortionModel::Equidistant);
  EXPECT_EQ(rf->rig.image_width, 512);  // from Camera.width / Camera.height, no --size
  EXPECT_NEAR(info.rotation_deg, angleDeg(T10), 1e-6);
  EXPECT_NEAR(rf->rig.baseline_m, baseline(T10), 1e-9);
  // The right camera's own values are used.
  EXPECT_NEAR(rf->model->K2.at<double>(0, 0), kFish1.fx, 1e-12);
  EXPECT_NEAR(rf->model->D2.at<double>(0, 1), kFish1.d[1], 1e-15);
  EXPECT_TRUE(info.warnings.empty()) << info.warnings.front();  // Camera.bf agrees
  EXPECT_NEAR(rf->rig.focal_px / kFish0.fx, 1.0, 0.10);
  expectTriangulatesTruth(*rf, kFish0, kFish1, T10, true, 1e-4);
  // Without its image-size keys: refused naming them, or sized by the caller.
  test::write(dir / "nosize.yaml", orbSlam3OldKb8(T10, true, false));
  EXPECT_FALSE(readRig(dir / "nosize.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("Camera.width/Camera.height"), std::string::npos) << why;
  EXPECT_NE(why.find(kRigNeedsImageSize), std::string::npos) << why;
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(512, 512)); };
  EXPECT_TRUE(readRig(dir / "nosize.yaml", o, nullptr, &why)) << why;
  // A fisheye file without the second camera is refused, never read as a pinhole rig.
  test::write(dir / "mono.yaml", orbSlam3OldKb8(T10, false));
  EXPECT_FALSE(readRig(dir / "mono.yaml", {}, nullptr, &why));
  EXPECT_NE(why.find("'Camera2.fx'"), std::string::npos) << why;
}

TEST(ForeignRigFormats, OpenCvStereoFileWithK1K2Names) {
  // One file as programs using cv::stereoCalibrate save it: K1 D1 K2 D2 R T E F, image size.
  const Cam c0{700.0, 700.0, 639.5, 359.5, {-0.1, 0.02, 0.0005, -0.0003}};
  const Cam c1{702.0, 701.0, 641.0, 361.0, {-0.11, 0.025, 0.0002, 0.0001}};
  const Eigen::Matrix4d T10 = stereoTransform(0.12, 0.8);
  cv::Mat R(3, 3, CV_64F), T(3, 1, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = T10(r, c);
    T.at<double>(r) = T10(r, 3);
  }
  TempDir dir;
  for (const std::string& size_keys : {std::string("imageSize"), std::string("width")}) {
    const std::string path = dir / ("stereo_" + size_keys + ".yml");
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (size_keys == "imageSize")
      fs << "imageSize" << std::vector<int>{1280, 720};
    else
      fs << "width" << 1280 << "height" << 720;
    fs << "K1" << K(c0) << "D1" << D(c0) << "K2" << K(c1) << "D2" << D(c1) << "R" << R << "T" << T
       << "E" << cv::Mat::eye(3, 3, CV_64F) << "F" << cv::Mat::eye(3, 3, CV_64F);
    fs.release();
    std::string why;
    RigReadInfo info;
    const auto rf = readRig(path, {}, &info, &why);
    ASSERT_TRUE(rf) << size_keys << ": " << why;
    EXPECT_EQ(info.format, "OpenCV stereo file (K1 D1 K2 D2 R T)");
    EXPECT_EQ(rf->rig.image_width, 1280);
    EXPECT_EQ(rf->rig.image_height, 720);
    EXPECT_NEAR(rf->rig.baseline_m, baseline(T10), 1e-9);
    EXPECT_NEAR(info.rotation_deg, angleDeg(T10), 1e-6);
    expectTriangulatesTruth(*rf, c0, c1, T10, false, 1e-4);
  }
  // Without a size: refused naming the keys looked for.
  {
    cv::FileStorage fs(dir / "nosize.yml", cv::FileStorage::WRITE);
    fs << "K1" << K(c0) << "D1" << D(c0) << "K2" << K(c1) << "D2" << D(c1) << "R" << R << "T" << T;
  }
  std::string why;
  EXPECT_FALSE(readRig(dir / "nosize.yml", {}, nullptr, &why));
  EXPECT_NE(why.find("imageSize"), std::string::npos) << why;
  // stereo_calib's split layout with K1/K2 names.
  {
    cv::Mat Rr1, Rr2, P1, P2, Q;
    cv::stereoRectify(K(c0), D(c0), K(c1), D(c1), cv::Size(1280, 720), R, T, Rr1, Rr2, P1, P2, Q,
                      cv::CALIB_ZERO_DISPARITY, 0.0);
    std::filesystem::create_directories(dir / "split");
    cv::FileStorage fi(dir / "split/intrinsics.yml", cv::FileStorage::WRITE);
    fi << "K1" << K(c0) << "D1" << D(c0) << "K2" << K(c1) << "D2" << D(c1);
    fi.release();
    cv::FileStorage fe(dir / "split/extrinsics.yml", cv::FileStorage::WRITE);
    fe << "R" << R << "T" << T << "R1" << Rr1 << "R2" << Rr2 << "P1" << P1 << "P2" << P2 << "Q"
       << Q;
  }
  RigReadOptions o;
  o.image_size = [] { return std::optional<cv::Size>(cv::Size(1280, 720)); };
  const auto split = readRig(dir / "split", o, nullptr, &why);
  ASSERT_TRUE(split) << why;
  EXPECT_NEAR(split->rig.baseline_m, baseline(T10), 1e-9);
}

TEST(ForeignRigFormats, A180DegreeLensKeepsItsCentreFocalAndTheFovCanBeSet) {
  // A T265-like pair: 848x800, 286 px, a 180-degree lens (theta 90 deg at r = 449 px).
  const Cam c0{286.0, 286.2, 423.5, 399.5, {-0.0051, 0.0397, -0.0366, 0.0057}};
  const Cam c1{285.4, 285.5, 424.1, 400.2, {-0.0048, 0.0390, -0.0360, 0.0056}};
  const Eigen::Matrix4d T10 = stereoTransform(0.064, 0.2);
  const Eigen::Matrix4d Tc0 = imuToCam0();
  const Eigen::Matrix4d L = T10;
  TempDir dir;
  test::write(dir / "camchain.yaml", kalibrCam(0, c0, "equidistant", 848, 800, &Tc0, nullptr) +
                                         kalibrCam(1, c1, "equidistant", 848, 800, nullptr, &L));
  std::string why;
  RigReadInfo info;
  auto rf = readRig(dir / "camchain.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_NEAR(rf->rig.focal_px / c0.fx, 1.0, 0.10);
  EXPECT_TRUE(has(info.notes, "fisheye rectification")) << "the choice is said";
  expectTriangulatesTruth(*rf, c0, c1, T10, true, 1e-4);
  // A wider view on request: f = (w / 2) / tan(fov / 2).
  RigReadOptions o;
  o.fisheye_fov_deg = 120.0;
  rf = readRig(dir / "camchain.yaml", o, nullptr, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_NEAR(rf->rig.focal_px, 424.0 / std::tan(60.0 * kPi / 180.0), 1e-9);
  expectTriangulatesTruth(*rf, c0, c1, T10, true, 1e-4);
  // Past what a pinhole image holds: refused, with the limit and the remedy.
  o.fisheye_fov_deg = 170.0;
  EXPECT_FALSE(readRig(dir / "camchain.yaml", o, nullptr, &why));
  EXPECT_NE(why.find("170 deg is more than a pinhole image can hold (at most 150 deg)"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find(kRigNeedsFov), std::string::npos) << why;
}

TEST(ForeignRigFormats, ToedInPinholePairGetsItsPrincipalPointBackInTheImage) {
  // Two cameras turned 45 degrees from each other: stereoRectify's common view puts the
  // rectified principal point outside the image; it is moved to the centre, and said.
  const Cam cam{600.0, 600.0, 319.5, 239.5, {0.0, 0.0, 0.0, 0.0}};
  const Eigen::Matrix4d T10 = stereoTransform(0.3, 45.0);
  TempDir dir;
  test::write(dir / "camchain.yaml", kalibrCam(0, cam, "radtan", 640, 480, nullptr, nullptr) +
                                         kalibrCam(1, cam, "radtan", 640, 480, nullptr, &T10));
  std::string why;
  RigReadInfo info;
  const auto rf = readRig(dir / "camchain.yaml", {}, &info, &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_TRUE(has(info.notes, "fell outside the image")) << "the move is said";
  EXPECT_NEAR(rf->rig.cx, 320.0, 1e-9);
  EXPECT_NEAR(rf->rig.cy, 240.0, 1e-9);
  EXPECT_NEAR(rf->rig.baseline_m, baseline(T10), 1e-9);
  expectTriangulatesTruth(*rf, cam, cam, T10, false, 1e-4);
}

}  // namespace
}  // namespace nbv
