// Calibration files in the formats readRig supports, written by the tests with the published
// calibration of EuRoC MH_01 (mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml: the VI-Sensor's
// two MT9M034 cameras, 752x480, radial-tangential distortion), and the values a test computes
// from them without nbv's reader.
#pragma once

#include <Eigen/Dense>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <string>

namespace nbv::test {

// EuRoC MH_01 cam0 / cam1 (published sensor.yaml values).
inline const double kEurocIntr0[4] = {458.654, 457.296, 367.215, 248.375};
inline const double kEurocDist0[4] = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05};
inline const double kEurocIntr1[4] = {457.587, 456.134, 379.999, 255.238};
inline const double kEurocDist1[4] = {-0.28368365, 0.07451284, -0.00010473, -3.55590700e-05};
inline const double kEurocTBS0[16] = {0.0148655429818,
                                      -0.999880929698,
                                      0.00414029679422,
                                      -0.0216401454975,
                                      0.999557249008,
                                      0.0149672133247,
                                      0.025715529948,
                                      -0.064676986768,
                                      -0.0257744366974,
                                      0.00375618835797,
                                      0.999660727178,
                                      0.00981073058949,
                                      0.0,
                                      0.0,
                                      0.0,
                                      1.0};
inline const double kEurocTBS1[16] = {0.0125552670891,
                                      -0.999755099723,
                                      0.0182237714554,
                                      -0.0198435579556,
                                      0.999598781151,
                                      0.0130119051815,
                                      0.0251588363115,
                                      0.0453689425024,
                                      -0.0253898008918,
                                      0.0179005838253,
                                      0.999517347078,
                                      0.00786212447038,
                                      0.0,
                                      0.0,
                                      0.0,
                                      1.0};
constexpr int kEurocWidth = 752, kEurocHeight = 480;
// ORB-SLAM2's published Examples/Stereo/EuRoC.yaml, rectified from the same calibration:
// Camera.fx and Camera.bf.
constexpr double kOrbSlam2EurocFx = 435.2046959714599, kOrbSlam2EurocBf = 47.90639384423901;

inline Eigen::Matrix4d eurocTBS(int cam) {
  return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(cam == 0 ? kEurocTBS0
                                                                                 : kEurocTBS1);
}
/// T_C1C0 = T_BS1^-1 T_BS0 (p_C1 = T_C1C0 p_C0), computed here with Eigen.
inline Eigen::Matrix4d eurocT10() {
  return eurocTBS(1).inverse() * eurocTBS(0);
}
/// The baseline: the distance between the two cameras' centres in the body frame.
inline double eurocBaseline() {
  return (eurocTBS(1).block<3, 1>(0, 3) - eurocTBS(0).block<3, 1>(0, 3)).norm();
}

inline std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}
inline std::string list(const double* v, int n) {
  std::string s = "[";
  for (int i = 0; i < n; ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}
inline std::string list(const cv::Mat& m) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  d = d.reshape(1, 1).clone();
  return list(d.ptr<double>(), static_cast<int>(d.total()));
}
inline std::string list(const Eigen::Matrix4d& T) {
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> r = T;
  return list(r.data(), 16);
}
inline void write(const std::string& path, const std::string& text) {
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

/// EuRoC's sensor.yaml (the dataset's own layout, with its %YAML:1.0 first line when `header`).
/// `translation_scale` multiplies T_BS's translation (1000: a file in millimetres).
inline std::string eurocSensorYaml(int cam, bool header = true, double translation_scale = 1.0,
                                   const std::string& model = "radial-tangential") {
  double T[16];
  for (int i = 0; i < 16; ++i) T[i] = (cam == 0 ? kEurocTBS0 : kEurocTBS1)[i];
  for (int r = 0; r < 3; ++r) T[4 * r + 3] *= translation_scale;
  std::ostringstream s;
  if (header) s << "%YAML:1.0\n";
  s << "# General sensor definitions.\nsensor_type: camera\ncomment: VI-Sensor cam" << cam
    << " (MT9M034)\n\n# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n"
    << "  data: " << list(T, 16) << "\n\n# Camera specific definitions.\nrate_hz: 20\n"
    << "resolution: [" << kEurocWidth << ", " << kEurocHeight << "]\ncamera_model: pinhole\n"
    << "intrinsics: " << list(cam == 0 ? kEurocIntr0 : kEurocIntr1, 4) << " #fu, fv, cu, cv\n"
    << "distortion_model: " << model << "\n"
    << "distortion_coefficients: " << list(cam == 0 ? kEurocDist0 : kEurocDist1, 4) << "\n";
  return s.str();
}

/// mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml under `seq`.
inline void writeEurocSensors(const std::string& seq, bool header = true) {
  write(seq + "/mav0/cam0/sensor.yaml", eurocSensorYaml(0, header));
  write(seq + "/mav0/cam1/sensor.yaml", eurocSensorYaml(1, header));
}

/// A Kalibr camchain with the EuRoC calibration (cam1.T_cn_cnm1 = T_C1C0).
inline std::string kalibrCamchain(const std::string& model = "radtan",
                                  const double* dist0 = kEurocDist0,
                                  const double* dist1 = kEurocDist1) {
  const Eigen::Matrix4d T = eurocT10();
  std::ostringstream s;
  s << "cam0:\n  cam_overlaps: [1]\n  camera_model: pinhole\n  distortion_coeffs: "
    << list(dist0, 4) << "\n  distortion_model: " << model
    << "\n  intrinsics: " << list(kEurocIntr0, 4) << "\n  resolution: [" << kEurocWidth << ", "
    << kEurocHeight << "]\n  rostopic: /cam0/image_raw\n";
  s << "cam1:\n  T_cn_cnm1:\n";
  for (int r = 0; r < 4; ++r)
    s << "  - [" << num(T(r, 0)) << ", " << num(T(r, 1)) << ", " << num(T(r, 2)) << ", "
      << num(T(r, 3)) << "]\n";
  s << "  cam_overlaps: [0]\n  camera_model: pinhole\n  distortion_coeffs: " << list(dist1, 4)
    << "\n  distortion_model: " << model << "\n  intrinsics: " << list(kEurocIntr1, 4)
    << "\n  resolution: [" << kEurocWidth << ", " << kEurocHeight
    << "]\n  rostopic: /cam1/image_raw\n";
  return s.str();
}

/// ORB-SLAM3's stereo settings (format 1.0) with the EuRoC calibration: Stereo.T_c1_c2 = T_C0C1.
/// With `type` "KannalaBrandt8" the coefficients are written as k1..k4 (equidistant).
inline std::string orbSlam3Settings(const std::string& type = "PinHole",
                                    const double* dist0 = kEurocDist0,
                                    const double* dist1 = kEurocDist1) {
  const Eigen::Matrix4d T01 = eurocT10().inverse();
  std::ostringstream s;
  s << "%YAML:1.0\n\nFile.version: \"1.0\"\n\nCamera.type: \"" << type << "\"\n\n";
  const bool kb = type == "KannalaBrandt8";
  for (int c = 0; c < 2; ++c) {
    const double* in = c == 0 ? kEurocIntr0 : kEurocIntr1;
    const double* d = c == 0 ? dist0 : dist1;
    const std::string p = "Camera" + std::to_string(c + 1) + ".";
    s << p << "fx: " << num(in[0]) << "\n"
      << p << "fy: " << num(in[1]) << "\n"
      << p << "cx: " << num(in[2]) << "\n"
      << p << "cy: " << num(in[3]) << "\n\n"
      << p << "k1: " << num(d[0]) << "\n"
      << p << "k2: " << num(d[1]) << "\n"
      << p << (kb ? "k3: " : "p1: ") << num(d[2]) << "\n"
      << p << (kb ? "k4: " : "p2: ") << num(d[3]) << "\n\n";
  }
  s << "Camera.width: 752\nCamera.height: 480\n\nCamera.fps: 20\nCamera.RGB: 1\n\n"
    << "Stereo.ThDepth: 60.0\nStereo.T_c1_c2: !!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: f\n"
    << "  data: " << list(T01) << "\n";
  return s.str();
}

/// The EuRoC pair as OpenCV matrices (K, D, R, T of x1 = R x0 + T) and its rectification by
/// cv::stereoRectify (alpha 0), which the ROS and ORB-SLAM2 fixtures carry as given.
struct EurocCv {
  cv::Mat K1, D1, K2, D2, R, T, R1, R2, P1, P2;
};
inline EurocCv eurocCv() {
  EurocCv e;
  e.K1 = (cv::Mat_<double>(3, 3) << kEurocIntr0[0], 0, kEurocIntr0[2], 0, kEurocIntr0[1],
          kEurocIntr0[3], 0, 0, 1);
  e.K2 = (cv::Mat_<double>(3, 3) << kEurocIntr1[0], 0, kEurocIntr1[2], 0, kEurocIntr1[1],
          kEurocIntr1[3], 0, 0, 1);
  e.D1 = cv::Mat(1, 4, CV_64F, const_cast<double*>(kEurocDist0)).clone();
  e.D2 = cv::Mat(1, 4, CV_64F, const_cast<double*>(kEurocDist1)).clone();
  const Eigen::Matrix4d T = eurocT10();
  e.R = (cv::Mat_<double>(3, 3) << T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0),
         T(2, 1), T(2, 2));
  e.T = (cv::Mat_<double>(3, 1) << T(0, 3), T(1, 3), T(2, 3));
  cv::Mat Q;
  cv::stereoRectify(e.K1, e.D1, e.K2, e.D2, cv::Size(kEurocWidth, kEurocHeight), e.R, e.T, e.R1,
                    e.R2, e.P1, e.P2, Q, cv::CALIB_ZERO_DISPARITY, 0.0);
  return e;
}

inline std::string rosMatrix(const char* key, int rows, int cols, const cv::Mat& m) {
  std::ostringstream s;
  s << key << ":\n  rows: " << rows << "\n  cols: " << cols << "\n  data: " << list(m) << "\n";
  return s.str();
}

/// A ROS camera_info file (camera_calibration's output) of one EuRoC camera.
inline std::string rosCameraInfo(int cam, const EurocCv& e,
                                 const std::string& model = "plumb_bob") {
  cv::Mat D = cv::Mat::zeros(1, 5, CV_64F);
  (cam == 0 ? e.D1 : e.D2).copyTo(D(cv::Rect(0, 0, 4, 1)));
  std::ostringstream s;
  s << "image_width: " << kEurocWidth << "\nimage_height: " << kEurocHeight
    << "\ncamera_name: " << (cam == 0 ? "left" : "right") << "\n"
    << rosMatrix("camera_matrix", 3, 3, cam == 0 ? e.K1 : e.K2) << "distortion_model: " << model
    << "\n"
    << rosMatrix("distortion_coefficients", 1, 5, D)
    << rosMatrix("rectification_matrix", 3, 3, cam == 0 ? e.R1 : e.R2)
    << rosMatrix("projection_matrix", 3, 4, cam == 0 ? e.P1 : e.P2);
  return s.str();
}

inline std::string orbMatrix(const std::string& key, int rows, int cols, const cv::Mat& m) {
  std::ostringstream s;
  s << key << ": !!opencv-matrix\n   rows: " << rows << "\n   cols: " << cols
    << "\n   dt: d\n   data: " << list(m) << "\n";
  return s.str();
}

/// ORB-SLAM2's stereo settings for raw EuRoC images (the layout of its Examples/Stereo/EuRoC.yaml).
inline std::string orbSlam2Settings(const EurocCv& e) {
  const double f = e.P1.at<double>(0, 0);
  std::ostringstream s;
  s << "%YAML:1.0\n\nCamera.fx: " << num(f) << "\nCamera.fy: " << num(f)
    << "\nCamera.cx: " << num(e.P1.at<double>(0, 2))
    << "\nCamera.cy: " << num(e.P1.at<double>(1, 2))
    << "\n\nCamera.k1: 0.0\nCamera.k2: 0.0\nCamera.p1: 0.0\nCamera.p2: 0.0\n\n"
    << "Camera.width: 752\nCamera.height: 480\n\nCamera.fps: 20.0\n\nCamera.bf: "
    << num(-e.P2.at<double>(0, 3)) << "\n\nCamera.RGB: 1\n\nThDepth: 35\n\n"
    << "LEFT.height: 480\nLEFT.width: 752\n";
  cv::Mat D1 = cv::Mat::zeros(1, 5, CV_64F), D2 = cv::Mat::zeros(1, 5, CV_64F);
  e.D1.copyTo(D1(cv::Rect(0, 0, 4, 1)));
  e.D2.copyTo(D2(cv::Rect(0, 0, 4, 1)));
  s << orbMatrix("LEFT.D", 1, 5, D1) << orbMatrix("LEFT.K", 3, 3, e.K1)
    << orbMatrix("LEFT.R", 3, 3, e.R1) << orbMatrix("LEFT.P", 3, 4, e.P1)
    << "\nRIGHT.height: 480\nRIGHT.width: 752\n"
    << orbMatrix("RIGHT.D", 1, 5, D2) << orbMatrix("RIGHT.K", 3, 3, e.K2)
    << orbMatrix("RIGHT.R", 3, 3, e.R2) << orbMatrix("RIGHT.P", 3, 4, e.P2);
  return s.str();
}

/// OpenCV stereo_calib's intrinsics.yml / extrinsics.yml of the EuRoC pair, with T in board
/// squares of `square_m` metres (no image size, as the sample writes them).
inline void writeStereoCalib(const std::string& dir, const EurocCv& e, double square_m) {
  std::filesystem::create_directories(dir);
  cv::FileStorage fi(dir + "/intrinsics.yml", cv::FileStorage::WRITE);
  fi << "M1" << e.K1 << "D1" << e.D1 << "M2" << e.K2 << "D2" << e.D2;
  fi.release();
  cv::Mat P2 = e.P2.clone();
  P2.at<double>(0, 3) /= square_m;
  cv::Mat T = e.T / square_m, Q = cv::Mat::eye(4, 4, CV_64F);
  cv::FileStorage fe(dir + "/extrinsics.yml", cv::FileStorage::WRITE);
  fe << "R" << e.R << "T" << T << "R1" << e.R1 << "R2" << e.R2 << "P1" << e.P1 << "P2" << P2 << "Q"
     << Q;
}

}  // namespace nbv::test
