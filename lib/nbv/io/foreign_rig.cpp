#include "nbv/io/foreign_rig.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include <opencv2/calib3d.hpp>

#include "nbv/io/fisheye_rectify.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/yaml_reader.hpp"

namespace nbv {
namespace {
namespace fs = std::filesystem;

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool isFile(const std::string& path) {
  std::error_code ec;
  return fs::is_regular_file(path, ec);
}

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

// A parsed YAML file (yaml_reader.hpp: OpenCV's dialect and plain YAML).
using Yaml = YamlFile;

std::optional<Yaml> loadYaml(const std::string& path, std::string* why) {
  if (!isFile(path)) {
    if (why) *why = path + ": cannot open rig file";
    return std::nullopt;
  }
  return readYamlFile(path, why, "rig file");
}

// Reads the numbers of a node: a scalar, a flat or nested sequence, or a matrix map with `data`
// (ROS, EuRoC, OpenCV's !!opencv-matrix).
bool numbers(const YAML::Node& node, std::vector<double>* out) {
  double v = 0;
  if (node.IsScalar()) {
    if (!yamlNumber(node, &v) || !std::isfinite(v)) return false;
    out->push_back(v);
    return true;
  }
  if (node.IsMap()) return yamlChild(node, "data").IsDefined() && numbers(node["data"], out);
  if (node.IsSequence()) {
    for (const auto& item : node)
      if (!numbers(item, out)) return false;
    return true;
  }
  return false;
}

// The reading context of one file: every error names the file and the key.
class Reader {
 public:
  Reader(const Yaml& y, std::string* why) : y_(y), why_(why) {}
  const YAML::Node& root() const { return y_.root; }
  const std::string& path() const { return y_.path; }

  bool fail(const std::string& what) const {
    if (why_) *why_ = y_.path + ": " + what;
    return false;
  }
  bool number(const YAML::Node& map, const std::string& key, double* out,
              const std::string& label = "") const {
    std::vector<double> v;
    if (!map.IsMap() || !map[key].IsDefined() || !numbers(map[key], &v) || v.size() != 1)
      return fail("missing or non-numeric key '" + (label.empty() ? key : label) + "'");
    *out = v[0];
    return true;
  }
  bool integer(const YAML::Node& map, const std::string& key, int* out) const {
    double v = 0.0;
    if (!number(map, key, &v)) return false;
    if (!(v >= 1.0 && v <= 1e6) || v != std::floor(v))
      return fail("'" + key + "' must be a positive whole number of pixels, got " + fmt(v));
    *out = static_cast<int>(v);
    return true;
  }
  // A rows x cols matrix (rows 0: a vector of any length > 0) from a node's numbers.
  bool matrix(const YAML::Node& map, const std::string& key, int rows, int cols, cv::Mat* out,
              const std::string& label = "") const {
    const std::string name = label.empty() ? key : label;
    std::vector<double> v;
    if (!map.IsMap() || !map[key].IsDefined() || !numbers(map[key], &v) || v.empty())
      return fail("missing or non-numeric key '" + name + "'");
    if (rows == 0) {
      *out = cv::Mat(v, true).reshape(1, 1);
      return true;
    }
    if (v.size() != static_cast<size_t>(rows * cols))
      return fail("'" + name + "' must hold " + std::to_string(rows * cols) + " numbers (" +
                  std::to_string(rows) + "x" + std::to_string(cols) + "), got " +
                  std::to_string(v.size()));
    *out = cv::Mat(v, true).reshape(1, rows);
    return true;
  }
  bool text(const YAML::Node& map, const std::string& key, std::string* out) const {
    return yamlText(yamlChild(map, key), out) || fail("missing key '" + key + "'");
  }
  bool distortionModel(const YAML::Node& map, const std::string& key, DistortionModel* out) const {
    std::string name;
    if (!text(map, key, &name)) return false;
    const auto m = parseDistortionModel(name);
    if (!m)
      return fail("unknown distortion model '" + name + "' (" + key +
                  "; supported: radtan / radial-tangential / plumb_bob / rational_polynomial, "
                  "equidistant / KannalaBrandt8)");
    *out = *m;
    return true;
  }

 private:
  const Yaml& y_;
  std::string* why_;
};

cv::Mat cameraMatrix(double fx, double fy, double cx, double cy) {
  return (cv::Mat_<double>(3, 3) << fx, 0, cx, 0, fy, cy, 0, 0, 1);
}

// An unrectified (or, with R1 R2 P1 P2 set, rectified as given) pair before plausibility checks.
struct Pair {
  Pair(std::string format_name, std::vector<std::string> paths)
      : format(std::move(format_name)), files(std::move(paths)) {}
  std::string format;
  std::vector<std::string> files;
  StereoModel model;  // K1 D1 K2 D2 R T (R1 R2 P1 P2 when given)
  std::optional<cv::Size> size;
  std::optional<double> bf_baseline;         // ORB-SLAM2's Camera.bf / Camera.fx, cross-checked
  std::string bf_against = "RIGHT.P";        // what bf_baseline is checked against
  std::vector<std::string> notes, warnings;  // for RigReadInfo
  std::string size_keys;  // the keys the image size was looked for under, when none was found
};

// R, T (x1 = R x0 + T) from a 4x4 homogeneous transform T_10.
void fromTransform(const cv::Mat& T10, StereoModel* m) {
  m->R = T10(cv::Rect(0, 0, 3, 3)).clone();
  m->T = T10(cv::Rect(3, 0, 1, 3)).clone();
}

// The extrinsics a given rectification implies: the rectified frames are x'_i = R_i x_i and
// x'_1 = x'_0 + t with P2 = K' [I | K'^-1 (Tx, Ty, 0)], so x_1 = R2^T (R1 x_0 + t).
void fromRectification(StereoModel* m) {
  const cv::Mat& P2 = m->P2;
  const cv::Mat t = (cv::Mat_<double>(3, 1) << P2.at<double>(0, 3) / P2.at<double>(0, 0),
                     P2.at<double>(1, 3) / P2.at<double>(1, 1), 0.0);
  m->R = m->R2.t() * m->R1;
  m->T = m->R2.t() * t;
}

bool isEurocSensor(const YAML::Node& r) {
  return yamlHas(r, "T_BS") && yamlHas(r, "intrinsics") && yamlHas(r, "distortion_coefficients");
}
bool isRosCameraInfo(const YAML::Node& r) {
  return yamlHas(r, "camera_matrix") && yamlHas(r, "distortion_coefficients") &&
         yamlHas(r, "projection_matrix");
}
bool isKalibr(const YAML::Node& r) {
  return yamlHas(r, "cam0") && yamlHas(r, "cam1") && r["cam0"].IsMap() && r["cam1"].IsMap();
}
// ORB-SLAM3's layouts: 1.0 (Camera1.*, Stereo.T_c1_c2) and the older one (Camera.type with
// Camera2.* or Tlr). A KannalaBrandt8 file is ORB-SLAM3's in any case (ORB-SLAM2 has no fisheye),
// so that one without Camera2 is refused by its missing key, never read as a pinhole rig.
bool isOrbSlam3(const YAML::Node& r) {
  std::string type;
  const bool kb = yamlHas(r, "Camera.type") && yamlText(r["Camera.type"], &type) &&
                  lower(type) == "kannalabrandt8";
  return yamlHas(r, "Camera1.fx") || kb ||
         (yamlHas(r, "Camera.type") &&
          (yamlHas(r, "Stereo.T_c1_c2") || yamlHas(r, "Camera2.fx") || yamlHas(r, "Tlr")));
}
bool isOrbSlam2(const YAML::Node& r) {
  return yamlHas(r, "Camera.fx") && (yamlHas(r, "Camera.bf") || yamlHas(r, "LEFT.K"));
}
bool isStereoCalibIntrinsics(const YAML::Node& r) {
  return (yamlHas(r, "M1") || yamlHas(r, "K1")) && yamlHas(r, "D1") && !yamlHas(r, "focal_px");
}
// An OpenCV stereo file of another program: the whole model in one file, K1 (or M1) D1 K2 (M2)
// D2 R T.
bool isOpenCvStereo(const YAML::Node& r) {
  return isStereoCalibIntrinsics(r) && (yamlHas(r, "K2") || yamlHas(r, "M2")) && yamlHas(r, "D2") &&
         yamlHas(r, "R") && yamlHas(r, "T");
}
bool isStereoCalibExtrinsics(const YAML::Node& r) {
  // Loose on purpose: a file with some of R T R1 R2 P1 P2 Q is stereo_calib's, and its reader
  // names the matrix that is missing.
  return ((yamlHas(r, "P1") && yamlHas(r, "P2")) || (yamlHas(r, "R") && yamlHas(r, "T"))) &&
         !yamlHas(r, "focal_px");
}
bool isOwn(const YAML::Node& r) {
  return yamlHas(r, "focal_px");
}

// One camera of an EuRoC sensor.yaml: K, D, model, resolution and T_BS.
bool readEurocCamera(const Reader& r, cv::Mat* K, cv::Mat* D, DistortionModel* model,
                     cv::Size* size, cv::Mat* T_BS) {
  std::string camera_model;
  if (yamlHas(r.root(), "camera_model")) {
    r.text(r.root(), "camera_model", &camera_model);
    if (lower(camera_model) != "pinhole")
      return r.fail("camera_model '" + camera_model + "' is not supported (pinhole only)");
  }
  cv::Mat intr, res;
  if (!r.matrix(r.root(), "intrinsics", 1, 4, &intr) ||
      !r.distortionModel(r.root(), "distortion_model", model) ||
      !r.matrix(r.root(), "distortion_coefficients", 0, 0, D) ||
      !r.matrix(r.root(), "resolution", 1, 2, &res) || !r.matrix(r.root(), "T_BS", 4, 4, T_BS))
    return false;
  *K = cameraMatrix(intr.at<double>(0), intr.at<double>(1), intr.at<double>(2), intr.at<double>(3));
  const double w = res.at<double>(0), h = res.at<double>(1);
  if (!(w >= 1 && h >= 1 && w <= 1e6 && h <= 1e6))
    return r.fail("resolution must be two positive numbers of pixels");
  *size = cv::Size(static_cast<int>(w), static_cast<int>(h));
  return true;
}

std::optional<Pair> readEurocPair(const Yaml& y0, const Yaml& y1, std::string* why) {
  const Reader r0(y0, why), r1(y1, why);
  Pair p("EuRoC sensor.yaml pair", {y0.path, y1.path});
  StereoModel& m = p.model;
  cv::Size s0, s1;
  DistortionModel d0{}, d1{};
  cv::Mat T0, T1;
  if (!readEurocCamera(r0, &m.K1, &m.D1, &d0, &s0, &T0) ||
      !readEurocCamera(r1, &m.K2, &m.D2, &d1, &s1, &T1))
    return std::nullopt;
  if (d0 != d1) {
    r1.fail("distortion model differs from " + y0.path + "'s");
    return std::nullopt;
  }
  if (s0 != s1) {
    r1.fail("resolution differs from " + y0.path + "'s");
    return std::nullopt;
  }
  m.distortion = d0;
  // p_B = T_BS p_S for either camera, so p_C1 = T_BS1^-1 T_BS0 p_C0.
  fromTransform(T1.inv() * T0, &m);
  p.size = s0;
  return p;
}

// Kalibr: cam0, cam1, ... each with camera_model, intrinsics [fu fv pu pv], distortion_model,
// distortion_coeffs, resolution [w h]; camN.T_cn_cnm1 = T_CnCn-1 (p_Cn = T p_Cn-1) and, in a
// camchain-imucam, camN.T_cam_imu = T_CnI.
int kalibrCameraCount(const YAML::Node& root) {
  int n = 0;
  while (n < 1000 && yamlHas(root, "cam" + std::to_string(n))) ++n;
  return n;
}

// One camera of a camchain. camera_model pinhole (or Kalibr's command-line names pinhole-radtan,
// pinhole-equi); the double-sphere, omni and extended unified models are refused by name.
bool readKalibrCamera(const Reader& r, int i, cv::Mat* K, cv::Mat* D, DistortionModel* model,
                      cv::Size* size) {
  const std::string cam = "cam" + std::to_string(i);
  const YAML::Node c = r.root()[cam];
  if (!c.IsMap()) return r.fail("'" + cam + "' is not a map");
  std::string camera_model;
  if (!r.text(c, "camera_model", &camera_model)) return false;
  const std::string cm = lower(camera_model);
  if (cm != "pinhole" && cm != "pinhole-radtan" && cm != "pinhole-equi")
    return r.fail(cam + ".camera_model '" + camera_model +
                  "' is not supported (pinhole with radtan or equidistant distortion only; "
                  "Kalibr's omni, ds and eucm models have no rectification in nbv)");
  cv::Mat intr, res;
  if (!r.matrix(c, "intrinsics", 1, 4, &intr, cam + ".intrinsics")) return false;
  std::string dm;
  if (yamlHas(c, "distortion_model") && yamlText(c["distortion_model"], &dm) &&
      lower(dm) == "none") {
    *model = DistortionModel::RadTan;  // Kalibr's "none": no distortion
    *D = cv::Mat::zeros(1, 4, CV_64F);
  } else {
    if (!yamlHas(c, "distortion_model") && cm != "pinhole")
      *model = cm == "pinhole-equi" ? DistortionModel::Equidistant : DistortionModel::RadTan;
    else if (!r.distortionModel(c, "distortion_model", model))
      return false;
    if (!r.matrix(c, "distortion_coeffs", 0, 0, D, cam + ".distortion_coeffs")) return false;
  }
  if (!r.matrix(c, "resolution", 1, 2, &res, cam + ".resolution")) return false;
  *K = cameraMatrix(intr.at<double>(0), intr.at<double>(1), intr.at<double>(2), intr.at<double>(3));
  const double w = res.at<double>(0), h = res.at<double>(1);
  if (!(w >= 1 && h >= 1 && w <= 1e6 && h <= 1e6))
    return r.fail(cam + ".resolution must be two positive numbers of pixels");
  *size = cv::Size(static_cast<int>(w), static_cast<int>(h));
  return true;
}

// T_CjCi (p_Cj = T p_Ci): the product of the T_cn_cnm1 links between the two cameras when every
// one is given, else T_Cj_imu T_Ci_imu^-1 from both cameras' T_cam_imu; *source says which.
bool kalibrTransform(const Reader& r, int i, int j, cv::Mat* T_ji, std::string* source) {
  const int lo = std::min(i, j), hi = std::max(i, j);
  auto camKey = [](int n, const char* key) { return "cam" + std::to_string(n) + "." + key; };
  bool links = true;
  for (int n = lo + 1; n <= hi; ++n)
    links = links && yamlHas(r.root()["cam" + std::to_string(n)], "T_cn_cnm1");
  const bool imu = yamlHas(r.root()["cam" + std::to_string(i)], "T_cam_imu") &&
                   yamlHas(r.root()["cam" + std::to_string(j)], "T_cam_imu");
  if (links || !imu) {
    cv::Mat T = cv::Mat::eye(4, 4, CV_64F);  // T_{C hi, C lo}
    for (int n = lo + 1; n <= hi; ++n) {
      cv::Mat link;
      if (!yamlHas(r.root()["cam" + std::to_string(n)], "T_cn_cnm1"))
        return r.fail("missing or non-numeric key '" + camKey(n, "T_cn_cnm1") + "' (and no " +
                      camKey(i, "T_cam_imu") + " and " + camKey(j, "T_cam_imu") +
                      " to derive the stereo transform from)");
      if (!r.matrix(r.root()["cam" + std::to_string(n)], "T_cn_cnm1", 4, 4, &link,
                    camKey(n, "T_cn_cnm1")))
        return false;
      T = link * T;
    }
    *T_ji = j > i ? T : cv::Mat(T.inv());
    *source = hi == lo + 1 ? camKey(hi, "T_cn_cnm1")
                           : "the T_cn_cnm1 of cam" + std::to_string(lo + 1) + " .. cam" +
                                 std::to_string(hi);
    return true;
  }
  cv::Mat Ti, Tj;
  if (!r.matrix(r.root()["cam" + std::to_string(i)], "T_cam_imu", 4, 4, &Ti,
                camKey(i, "T_cam_imu")) ||
      !r.matrix(r.root()["cam" + std::to_string(j)], "T_cam_imu", 4, 4, &Tj,
                camKey(j, "T_cam_imu")))
    return false;
  // p_Cj = T_CjI p_I = T_CjI T_CiI^-1 p_Ci.
  *T_ji = Tj * Ti.inv();
  *source = camKey(j, "T_cam_imu") + " T_cam_imu^-1 of cam" + std::to_string(i) +
            " (the file has no " + camKey(hi, "T_cn_cnm1") + ")";
  return true;
}

std::optional<Pair> readKalibr(const Yaml& y, const RigReadOptions& o, std::string* why) {
  const Reader r(y, why);
  Pair p("Kalibr camchain", {y.path});
  StereoModel& m = p.model;
  const int n = kalibrCameraCount(r.root());
  int cams[2] = {0, 1};
  if (!o.cams.empty()) {
    if (o.cams.size() != 2 || o.cams[0] == o.cams[1] || o.cams[0] < 0 || o.cams[1] < 0 ||
        o.cams[0] >= n || o.cams[1] >= n) {
      std::string asked;
      for (int c : o.cams) asked += (asked.empty() ? "" : ",") + std::to_string(c);
      r.fail("cameras " + asked + ": " + kRigNeedsCams +
             " as two different cameras of cam0 .. cam" + std::to_string(n - 1));
      return std::nullopt;
    }
    cams[0] = o.cams[0];
    cams[1] = o.cams[1];
  }
  cv::Size sizes[2];
  DistortionModel models[2]{};
  for (Eye eye : kEyes) {
    const int i = eyeIndex(eye);
    if (!readKalibrCamera(r, cams[i], eye == Eye::Left ? &m.K1 : &m.K2,
                          eye == Eye::Left ? &m.D1 : &m.D2, &models[i], &sizes[i]))
      return std::nullopt;
  }
  const std::string c0 = "cam" + std::to_string(cams[0]), c1 = "cam" + std::to_string(cams[1]);
  if (models[0] != models[1] || sizes[0] != sizes[1]) {
    r.fail(c0 + " and " + c1 + " differ in distortion model or resolution");
    return std::nullopt;
  }
  cv::Mat T10;
  std::string source;
  if (!kalibrTransform(r, cams[0], cams[1], &T10, &source)) return std::nullopt;
  fromTransform(T10, &m);
  m.distortion = models[0];
  p.size = sizes[0];
  if (n > 2 || !o.cams.empty())
    p.notes.push_back("cameras: " + c0 + " (left) and " + c1 + " (right) of " + std::to_string(n) +
                      " in the chain (cam0 .. cam" + std::to_string(n - 1) + ")");
  if (n > 2 && o.cams.empty())
    p.warnings.push_back("the camchain has " + std::to_string(n) +
                         " cameras: cam0 and cam1 are used; to use another pair, " + kRigNeedsCams);
  if (source != "cam1.T_cn_cnm1" || !o.cams.empty())
    p.notes.push_back("stereo transform: " + source);
  return p;
}

// One side of a ROS camera_info pair or of ORB-SLAM2's LEFT./RIGHT. keys.
bool readRectifiedCamera(const Reader& r, const std::string& prefix, const char* k, const char* d,
                         const char* rr, const char* pp, cv::Mat* K, cv::Mat* D, cv::Mat* R,
                         cv::Mat* P) {
  return r.matrix(r.root(), prefix + k, 3, 3, K) && r.matrix(r.root(), prefix + d, 0, 0, D) &&
         r.matrix(r.root(), prefix + rr, 3, 3, R) && r.matrix(r.root(), prefix + pp, 3, 4, P);
}

std::optional<Pair> readRosPair(const Yaml& y0, const Yaml& y1, std::string* why) {
  const Reader r0(y0, why), r1(y1, why);
  Pair p("ROS camera_info pair", {y0.path, y1.path});
  StereoModel& m = p.model;
  if (!readRectifiedCamera(r0, "", "camera_matrix", "distortion_coefficients",
                           "rectification_matrix", "projection_matrix", &m.K1, &m.D1, &m.R1,
                           &m.P1) ||
      !readRectifiedCamera(r1, "", "camera_matrix", "distortion_coefficients",
                           "rectification_matrix", "projection_matrix", &m.K2, &m.D2, &m.R2, &m.P2))
    return std::nullopt;
  DistortionModel d0 = DistortionModel::RadTan, d1 = DistortionModel::RadTan;
  if (yamlHas(r0.root(), "distortion_model") &&
      !r0.distortionModel(r0.root(), "distortion_model", &d0))
    return std::nullopt;
  if (yamlHas(r1.root(), "distortion_model") &&
      !r1.distortionModel(r1.root(), "distortion_model", &d1))
    return std::nullopt;
  if (d0 != d1) {
    r1.fail("distortion model differs from " + y0.path + "'s");
    return std::nullopt;
  }
  m.distortion = d0;
  int w0 = 0, h0 = 0, w1 = 0, h1 = 0;
  if (!r0.integer(r0.root(), "image_width", &w0) || !r0.integer(r0.root(), "image_height", &h0) ||
      !r1.integer(r1.root(), "image_width", &w1) || !r1.integer(r1.root(), "image_height", &h1))
    return std::nullopt;
  if (w0 != w1 || h0 != h1) {
    r1.fail("image size differs from " + y0.path + "'s");
    return std::nullopt;
  }
  if (std::abs(m.P2.at<double>(0, 3)) < std::abs(m.P1.at<double>(0, 3))) {
    r0.fail("projection_matrix has a larger Tx than " + y1.path +
            "'s: give the left camera first (left.yaml,right.yaml)");
    return std::nullopt;
  }
  p.size = cv::Size(w0, h0);
  fromRectification(&m);
  return p;
}

// ORB-SLAM2: Camera.* (rectified intrinsics, bf = f b) and, for raw images, LEFT.* / RIGHT.*.
std::optional<Pair> readOrbSlam2(const Yaml& y, std::string* why) {
  const Reader r(y, why);
  Pair p("ORB-SLAM2 stereo settings", {y.path});
  double fx = 0, fy = 0, cx = 0, cy = 0, bf = 0;
  if (!r.number(r.root(), "Camera.fx", &fx) || !r.number(r.root(), "Camera.fy", &fy) ||
      !r.number(r.root(), "Camera.cx", &cx) || !r.number(r.root(), "Camera.cy", &cy) ||
      !r.number(r.root(), "Camera.bf", &bf))
    return std::nullopt;
  if (!(fx > 0.0)) {
    r.fail("Camera.fx must be > 0");
    return std::nullopt;
  }
  p.bf_baseline = bf / fx;
  int w = 0, h = 0;
  if (yamlHas(r.root(), "Camera.width") || yamlHas(r.root(), "Camera.height")) {
    if (!r.integer(r.root(), "Camera.width", &w) || !r.integer(r.root(), "Camera.height", &h))
      return std::nullopt;
    p.size = cv::Size(w, h);
  }
  StereoModel& m = p.model;
  if (yamlHas(r.root(), "LEFT.K") || yamlHas(r.root(), "RIGHT.K")) {
    if (!readRectifiedCamera(r, "LEFT.", "K", "D", "R", "P", &m.K1, &m.D1, &m.R1, &m.P1) ||
        !readRectifiedCamera(r, "RIGHT.", "K", "D", "R", "P", &m.K2, &m.D2, &m.R2, &m.P2))
      return std::nullopt;
    if (yamlHas(r.root(), "LEFT.width") && yamlHas(r.root(), "LEFT.height")) {
      if (!r.integer(r.root(), "LEFT.width", &w) || !r.integer(r.root(), "LEFT.height", &h))
        return std::nullopt;
      p.size = cv::Size(w, h);
    }
    fromRectification(&m);
  } else {
    // Already rectified (e.g. KITTI's settings): the pinhole f = fx, b = bf / fx, no distortion.
    m.K1 = cameraMatrix(fx, fy, cx, cy);
    m.K2 = m.K1.clone();
    m.D1 = cv::Mat::zeros(1, 5, CV_64F);
    m.D2 = m.D1.clone();
    m.R = cv::Mat::eye(3, 3, CV_64F);
    m.T = (cv::Mat_<double>(3, 1) << -bf / fx, 0, 0);
    m.R1 = m.R.clone();
    m.R2 = m.R.clone();
    m.P1 = (cv::Mat_<double>(3, 4) << fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1, 0);
    m.P2 = m.P1.clone();
    m.P2.at<double>(0, 3) = -bf;
  }
  return p;
}

// The image size under the first pair of keys the file has (e.g. Camera.width, Camera.height);
// none: std::nullopt with *looked listing them (the message of a refusal when nothing else gives
// the size). False (the file refused) when a key is there but not a whole number of pixels.
bool sizeFromKeys(const Reader& r, const std::vector<std::pair<std::string, std::string>>& keys,
                  std::optional<cv::Size>* out, std::string* looked) {
  for (const auto& [wk, hk] : keys) {
    if (!yamlHas(r.root(), wk) && !yamlHas(r.root(), hk)) continue;
    int w = 0, h = 0;
    if (!r.integer(r.root(), wk, &w) || !r.integer(r.root(), hk, &h)) return false;
    *out = cv::Size(w, h);
    return true;
  }
  looked->clear();
  for (const auto& [wk, hk] : keys) *looked += (looked->empty() ? "" : ", ") + wk + "/" + hk;
  return true;
}

// The image-size keys of OpenCV stereo files: image_width/image_height, width/height, and the
// pairs [w, h] under imageSize, image_size, ImageSize, size.
bool openCvImageSize(const Reader& r, std::optional<cv::Size>* out, std::string* looked) {
  if (!sizeFromKeys(r, {{"image_width", "image_height"}, {"width", "height"}}, out, looked))
    return false;
  if (*out) return true;
  for (const char* key : {"imageSize", "image_size", "ImageSize", "size"}) {
    if (!yamlHas(r.root(), key)) continue;
    cv::Mat wh;
    if (!r.matrix(r.root(), key, 1, 2, &wh)) return false;
    const double w = wh.at<double>(0), h = wh.at<double>(1);
    if (!(w >= 1 && h >= 1 && w <= 1e6 && h <= 1e6) || w != std::floor(w) || h != std::floor(h))
      return r.fail(std::string("'") + key + "' must be two whole numbers of pixels [w, h]");
    *out = cv::Size(static_cast<int>(w), static_cast<int>(h));
    return true;
  }
  *looked += ", imageSize, image_size";
  return true;
}

// One OpenCV stereo file (cv::stereoCalibrate's results as another program saves them): K1 (or
// M1) D1 K2 (M2) D2 R (3x3 or a Rodrigues vector) T, optionally R1 R2 P1 P2 (used as given when all
// four are there), distortion_model, and an image size (openCvImageSize).
std::optional<Pair> readOpenCvStereo(const Yaml& y, std::string* why) {
  const Reader r(y, why);
  Pair p("OpenCV stereo file (K1 D1 K2 D2 R T)", {y.path});
  StereoModel& m = p.model;
  const char* k1 = yamlHas(r.root(), "K1") ? "K1" : "M1";
  const char* k2 = yamlHas(r.root(), "K2") ? "K2" : "M2";
  if (!r.matrix(r.root(), k1, 3, 3, &m.K1) || !r.matrix(r.root(), "D1", 0, 0, &m.D1) ||
      !r.matrix(r.root(), k2, 3, 3, &m.K2) || !r.matrix(r.root(), "D2", 0, 0, &m.D2) ||
      !r.matrix(r.root(), "R", 0, 0, &m.R) || !r.matrix(r.root(), "T", 0, 0, &m.T))
    return std::nullopt;
  if (m.R.total() == 9)
    m.R = m.R.reshape(1, 3);
  else if (m.R.total() != 3) {
    r.fail("'R' must hold 9 numbers (3x3) or 3 (a Rodrigues vector), got " +
           std::to_string(m.R.total()));
    return std::nullopt;
  }
  if (m.T.total() != 3) {
    r.fail("'T' must hold 3 numbers, got " + std::to_string(m.T.total()));
    return std::nullopt;
  }
  m.T = m.T.reshape(1, 3);
  if (yamlHas(r.root(), "distortion_model") &&
      !r.distortionModel(r.root(), "distortion_model", &m.distortion))
    return std::nullopt;
  if (yamlHas(r.root(), "R1") && yamlHas(r.root(), "R2") && yamlHas(r.root(), "P1") &&
      yamlHas(r.root(), "P2")) {
    if (!r.matrix(r.root(), "R1", 3, 3, &m.R1) || !r.matrix(r.root(), "R2", 3, 3, &m.R2) ||
        !r.matrix(r.root(), "P1", 3, 4, &m.P1) || !r.matrix(r.root(), "P2", 3, 4, &m.P2))
      return std::nullopt;
    p.notes.push_back("rectification: R1 R2 P1 P2 of the file, as given");
  }
  if (!openCvImageSize(r, &p.size, &p.size_keys)) return std::nullopt;
  return p;
}

// ORB-SLAM3: Camera.type PinHole (k1 k2 p1 p2 [k3]) or KannalaBrandt8 (k1..k4).
//  - Version 1.0 (File.version "1.0"): Camera1.* and Camera2.*, Stereo.T_c1_c2 = T_C0C1 (so
//    T_C1C0 is its inverse); Camera.type Rectified: Camera1.* and Stereo.b.
//  - The older layout (ORB-SLAM3 before 1.0): Camera.* (left) and Camera2.* (right), Tlr = T_C0C1
//    (3x4 or 4x4; "the transformation from the right camera to the left one") and Camera.bf.
// The image size: Camera.width / Camera.height (both layouts), else LEFT.width / LEFT.height.
std::optional<Pair> readOrbSlam3(const Yaml& y, std::string* why) {
  const Reader r(y, why);
  const bool v1 = yamlHas(r.root(), "Camera1.fx");
  Pair p(v1 ? "ORB-SLAM3 stereo settings" : "ORB-SLAM3 stereo settings (layout before 1.0)",
         {y.path});
  std::string type;
  if (!r.text(r.root(), "Camera.type", &type)) return std::nullopt;
  const std::string t = lower(type);
  if (t != "pinhole" && t != "kannalabrandt8" && t != "rectified") {
    r.fail("unknown Camera.type '" + type + "' (supported: PinHole, KannalaBrandt8, Rectified)");
    return std::nullopt;
  }
  if (!v1 && t == "rectified") {
    r.fail("Camera.type Rectified needs Camera1.fx (ORB-SLAM3 1.0 layout)");
    return std::nullopt;
  }
  if (!sizeFromKeys(r, {{"Camera.width", "Camera.height"}, {"LEFT.width", "LEFT.height"}}, &p.size,
                    &p.size_keys))
    return std::nullopt;
  StereoModel& m = p.model;
  m.distortion = t == "kannalabrandt8" ? DistortionModel::Equidistant : DistortionModel::RadTan;
  for (Eye eye : kEyes) {
    if (t == "rectified" && eye == Eye::Right) break;  // one camera: Camera1 (left) only
    const std::string c = v1 ? "Camera" + std::to_string(eyeIndex(eye) + 1) + "."
                             : (eye == Eye::Left ? "Camera." : "Camera2.");
    double fx = 0, fy = 0, cx = 0, cy = 0;
    if (!r.number(r.root(), c + "fx", &fx) || !r.number(r.root(), c + "fy", &fy) ||
        !r.number(r.root(), c + "cx", &cx) || !r.number(r.root(), c + "cy", &cy))
      return std::nullopt;
    std::vector<std::string> keys;
    if (t == "kannalabrandt8")
      keys = {"k1", "k2", "k3", "k4"};
    else if (t == "pinhole")
      keys = yamlHas(r.root(), c + "k3") ? std::vector<std::string>{"k1", "k2", "p1", "p2", "k3"}
                                         : std::vector<std::string>{"k1", "k2", "p1", "p2"};
    std::vector<double> d;
    for (const auto& k : keys) {
      double v = 0;
      if (!r.number(r.root(), c + k, &v)) return std::nullopt;
      d.push_back(v);
    }
    cv::Mat D = d.empty() ? cv::Mat::zeros(1, 5, CV_64F) : cv::Mat(d, true).reshape(1, 1);
    (eye == Eye::Left ? m.K1 : m.K2) = cameraMatrix(fx, fy, cx, cy);
    (eye == Eye::Left ? m.D1 : m.D2) = D;
  }
  if (t == "rectified") {
    double b = 0;
    if (!r.number(r.root(), "Stereo.b", &b)) return std::nullopt;
    const double fx = m.K1.at<double>(0, 0), cx = m.K1.at<double>(0, 2), cy = m.K1.at<double>(1, 2);
    m.K2 = m.K1.clone();
    m.D2 = m.D1.clone();
    m.R = cv::Mat::eye(3, 3, CV_64F);
    m.T = (cv::Mat_<double>(3, 1) << -b, 0, 0);
    m.R1 = m.R.clone();
    m.R2 = m.R.clone();
    m.P1 = (cv::Mat_<double>(3, 4) << fx, 0, cx, 0, 0, fx, cy, 0, 0, 0, 1, 0);
    m.P2 = m.P1.clone();
    m.P2.at<double>(0, 3) = -fx * b;
    return p;
  }
  cv::Mat T01;
  if (v1) {
    if (!r.matrix(r.root(), "Stereo.T_c1_c2", 4, 4, &T01)) return std::nullopt;
  } else {
    std::vector<double> v;
    if (!yamlHas(r.root(), "Tlr") || !numbers(r.root()["Tlr"], &v)) {
      r.fail("missing or non-numeric key 'Tlr' (the transform between the cameras)");
      return std::nullopt;
    }
    if (v.size() != 12 && v.size() != 16) {
      r.fail("'Tlr' must hold 12 (3x4) or 16 (4x4) numbers, got " + std::to_string(v.size()));
      return std::nullopt;
    }
    v.resize(12);
    for (double e : {0.0, 0.0, 0.0, 1.0}) v.push_back(e);
    T01 = cv::Mat(v, true).reshape(1, 4);
    if (yamlHas(r.root(), "Camera.bf")) {
      double bf = 0;
      if (!r.number(r.root(), "Camera.bf", &bf)) return std::nullopt;
      p.bf_baseline = bf / m.K1.at<double>(0, 0);
      p.bf_against = "Tlr";
    }
  }
  fromTransform(T01.inv(), &m);
  return p;
}

// The partner of a file of a pair: `from` -> `to` in the file name, else in the parent folder's
// name (EuRoC's cam0/sensor.yaml -> cam1/sensor.yaml).
std::string partner(const std::string& path, const std::string& from, const std::string& to) {
  const fs::path p(path);
  std::string name = p.filename().string();
  size_t at = name.rfind(from);
  if (at != std::string::npos) {
    name.replace(at, from.size(), to);
    return (p.parent_path() / name).string();
  }
  const fs::path parent = p.parent_path();
  std::string dir = parent.filename().string();
  at = dir.rfind(from);
  if (at == std::string::npos) return "";
  dir.replace(at, from.size(), to);
  return (parent.parent_path() / dir / p.filename()).string();
}

std::optional<RigFile> fail(const std::string& what, std::string* why) {
  if (why) *why = what;
  return std::nullopt;
}

// Scales a model's translation (T, the last column of P2, Q's 1/Tx) by s.
void scaleTranslation(StereoModel* m, double s) {
  if (!m->T.empty()) m->T = m->T * s;
  if (!m->P2.empty()) m->P2.col(3) = m->P2.col(3) * s;
  if (!m->Q.empty() && m->Q.rows == 4 && m->Q.cols == 4) {
    cv::Mat Q;
    m->Q.convertTo(Q, CV_64F);
    Q.at<double>(3, 2) /= s;
    Q.at<double>(3, 3) /= s;
    m->Q = Q;
  }
}

// A baseline in [kMinBaselineM, kMaxBaselineM] or a refusal naming the files and the remedy.
bool plausibleBaseline(double b, const std::string& files, bool stereo_calib, bool scaled,
                       std::string* why) {
  if (plausibleBaselineM(b)) return true;
  if (why) {
    *why = files + ": baseline " + fmt(b) + (scaled ? " m" : " (in the file's units)") +
           " is outside 1 mm .. 2 m";
    if (!scaled)
      *why += stereo_calib
                  ? std::string("; stereo_calib's T is in board squares: ") + kRigNeedsSquareSize
                  : std::string("; if the file is not in metres, ") + kRigNeedsUnit;
  }
  return false;
}

std::string join(const std::vector<std::string>& files) {
  std::string s;
  for (const auto& f : files) s += (s.empty() ? "" : " + ") + f;
  return s;
}

void fillInfo(const RigFile& rf, const std::string& format, const std::vector<std::string>& files,
              RigReadInfo* info) {
  if (!info) return;
  info->format = format;
  info->files = files;
  if (rf.model && !rf.model->K1.empty()) {
    cv::Mat K;
    rf.model->K1.convertTo(K, CV_64F);
    info->input_focal_px = K.at<double>(0, 0);
  } else {
    info->input_focal_px = rf.rig.focal_px;
  }
  info->rotation_deg = rf.model && !rf.model->R.empty() ? rotationAngleDeg(rf.model->R) : 0.0;
  if (rf.model && !rf.model->K1.empty() && !rf.model->K2.empty()) {
    for (const cv::Mat* Km : {&rf.model->K1, &rf.model->K2}) {
      cv::Mat K;
      Km->convertTo(K, CV_64F);
      const double fin = K.at<double>(0, 0);
      if (std::abs(rf.rig.focal_px / fin - 1.0) > 0.2) {
        info->warnings.push_back("rectified focal length " + fmt(rf.rig.focal_px) +
                                 " px differs from the input's " + fmt(fin) +
                                 " px by more than 20%");
        break;
      }
    }
  }
}

// A rectified principal point outside the image (a pinhole pair with a large rotation between
// the eyes, which stereoRectify turns towards each other): both rectified cameras are moved to
// the image centre, cx' = (w - 1) / 2, cy' = (h - 1) / 2 (OpenCV's convention). The rectified
// principal point is a free choice (a shift of both rectified images): rows stay aligned and the
// disparities unchanged.
bool recentre(StereoModel* m, cv::Size size) {
  const double cx = m->P1.at<double>(0, 2), cy = m->P1.at<double>(1, 2);
  if (cx + 0.5 >= 0.0 && cx + 0.5 <= size.width && cy + 0.5 >= 0.0 && cy + 0.5 <= size.height)
    return false;
  for (cv::Mat* P : {&m->P1, &m->P2}) {
    P->at<double>(0, 2) = 0.5 * (size.width - 1);
    P->at<double>(1, 2) = 0.5 * (size.height - 1);
  }
  return true;
}

std::string point(double x, double y) {
  return "(" + fmt(x) + ", " + fmt(y) + ")";
}

// Rectifies a pair, checks it and makes it nbv's rig.
std::optional<RigFile> finish(Pair p, const RigReadOptions& o, RigReadInfo* info,
                              std::string* why) {
  const std::string files = join(p.files);
  if (!o.cams.empty() && p.format != "Kalibr camchain" &&
      !(o.cams.size() == 2 && o.cams[0] == 0 && o.cams[1] == 1))
    return fail(
        files + ": a pair of cameras was chosen, but a " + p.format + " describes two cameras only",
        why);
  if (!p.size && o.image_size) p.size = o.image_size();
  if (!p.size)
    return fail(files + ": the file gives no image size" +
                    (p.size_keys.empty() ? "" : " (looked for " + p.size_keys + ")") +
                    " (and no image of a sequence gives it); " + kRigNeedsImageSize,
                why);
  StereoModel& m = p.model;
  m.image_size = *p.size;
  const bool scaled = o.baseline_units_m > 0.0;
  if (scaled) {
    scaleTranslation(&m, o.baseline_units_m);
    if (p.bf_baseline) *p.bf_baseline *= o.baseline_units_m;
  }
  const bool given = !m.R1.empty() && !m.R2.empty() && !m.P1.empty() && !m.P2.empty();
  std::string bad;
  if (m.distortion == DistortionModel::Equidistant && !given && m.canRectify() &&
      m.D1.total() == 4 && m.D2.total() == 4) {
    FisheyeRectification fr;
    if (!fisheyeRectification(m.K1, m.D1, m.K2, m.D2, m.R, m.T, *p.size, o.fisheye_fov_deg, &fr,
                              &bad))
      return fail(files + ": " + bad + "; " + kRigNeedsFov, why);
    m.R1 = fr.R1;
    m.R2 = fr.R2;
    m.P1 = fr.P1;
    m.P2 = fr.P2;
    p.notes.push_back("fisheye rectification: focal length " + fmt(fr.focal_px) + " px (raw " +
                      fmt(fr.raw_focal_px) + " px at the image centre), horizontal field of view " +
                      fmt(fr.fov_deg) + " deg" + (o.fisheye_fov_deg > 0.0 ? " (as asked)" : ""));
  }
  auto rect = Rectifier::create(m, *p.size, &bad);
  if (!rect) return fail(files + ": " + bad, why);
  m.R1 = rect->R1().clone();
  m.R2 = rect->R2().clone();
  m.P1 = rect->P1().clone();
  m.P2 = rect->P2().clone();
  if (!given && recentre(&m, *p.size)) {
    const StereoRig before = rect->rectifiedRig();
    rect = Rectifier::create(m, *p.size, &bad);
    if (!rect) return fail(files + ": " + bad, why);
    p.notes.push_back("rectified principal point " + point(before.cx, before.cy) +
                      " px fell outside the image: moved to its centre " +
                      point(rect->rectifiedRig().cx, rect->rectifiedRig().cy) + " px");
  }
  RigFile out;
  out.rig = rect->rectifiedRig();
  out.model = m;
  if (!plausibleBaseline(out.rig.baseline_m, files, false, scaled, why)) return std::nullopt;
  if (!checkPlausibleRig(out.rig, &bad)) return fail(files + ": " + bad, why);
  fillInfo(out, p.format, p.files, info);
  if (info && p.bf_baseline &&
      std::abs(*p.bf_baseline - out.rig.baseline_m) > 0.01 * out.rig.baseline_m)
    info->warnings.push_back("Camera.bf / Camera.fx = " + fmt(*p.bf_baseline) +
                             " differs from the baseline of " + p.bf_against + ", " +
                             fmt(out.rig.baseline_m));
  if (info) {
    for (const auto& w : p.warnings) info->warnings.push_back(w);
    info->notes = p.notes;
    if (!p.notes.empty() && !m.K1.empty()) {
      cv::Mat K;
      m.K1.convertTo(K, CV_64F);
      info->notes.push_back("principal point of the raw left image: " +
                            point(K.at<double>(0, 2) + 0.5, K.at<double>(1, 2) + 0.5) +
                            " px (nbv's convention); rectified: " + point(out.rig.cx, out.rig.cy) +
                            " px");
    }
  }
  return out;
}

std::optional<RigFile> readStereoCalib(const std::string& intr, const std::string& extr,
                                       const Yaml* yi, const Yaml* ye, const RigReadOptions& o,
                                       RigReadInfo* info, std::string* why) {
  const bool sized =
      (yi && yamlHas(yi->root, "image_width")) || (ye && yamlHas(ye->root, "image_width"));
  cv::Size size;
  if (!sized) {
    // Another image-size key of either file (imageSize, width/height, ...).
    std::optional<cv::Size> s;
    std::string looked;
    for (const Yaml* yf : {yi, ye}) {
      if (!yf || s) continue;
      if (!openCvImageSize(Reader(*yf, why), &s, &looked)) return std::nullopt;
    }
    if (!s && o.image_size) s = o.image_size();
    if (!s)
      return fail(intr + " + " + extr + ": OpenCV stereo_calib files hold no image size; " +
                      kRigNeedsImageSize +
                      " or read them with a sequence, whose first image gives it",
                  why);
    size = *s;
  }
  auto rf = loadStereoCalibFiles(intr, extr, why, size);
  if (!rf) return std::nullopt;
  const double scale = o.square_m > 0.0 ? o.square_m : o.baseline_units_m;
  if (scale > 0.0) {
    rf->rig.baseline_m *= scale;
    if (rf->model) scaleTranslation(&*rf->model, scale);
  }
  if (!plausibleBaseline(rf->rig.baseline_m, intr + " + " + extr, true, scale > 0.0, why))
    return std::nullopt;
  if (std::string bad; !checkPlausibleRig(rf->rig, &bad))
    return fail(intr + " + " + extr + ": " + bad, why);
  fillInfo(*rf, "OpenCV stereo_calib intrinsics/extrinsics", {intr, extr}, info);
  return rf;
}

std::optional<RigFile> readOwn(const std::string& path, const RigReadOptions&, RigReadInfo* info,
                               std::string* why) {
  auto rf = loadRigFile(path, why);
  if (rf) fillInfo(*rf, "nbv rig file", {path}, info);
  return rf;
}

std::optional<RigFile> readPair(const std::string& a, const std::string& b, const RigReadOptions& o,
                                RigReadInfo* info, std::string* why) {
  const auto ya = loadYaml(a, why);
  if (!ya) return std::nullopt;
  const auto yb = loadYaml(b, why);
  if (!yb) return std::nullopt;
  if (isEurocSensor(ya->root) && isEurocSensor(yb->root)) {
    auto p = readEurocPair(*ya, *yb, why);
    return p ? finish(*p, o, info, why) : std::nullopt;
  }
  if (isRosCameraInfo(ya->root) && isRosCameraInfo(yb->root)) {
    auto p = readRosPair(*ya, *yb, why);
    return p ? finish(*p, o, info, why) : std::nullopt;
  }
  if (isOpenCvStereo(ya->root) && !isOpenCvStereo(yb->root))
    return fail(a + "," + b + ": " + a + " holds the whole stereo model; give it alone", why);
  if (isStereoCalibIntrinsics(ya->root) && isStereoCalibExtrinsics(yb->root))
    return readStereoCalib(a, b, &*ya, &*yb, o, info, why);
  if (isStereoCalibExtrinsics(ya->root) && isStereoCalibIntrinsics(yb->root))
    return readStereoCalib(b, a, &*yb, &*ya, o, info, why);
  return fail(a + "," + b +
                  ": not a supported pair (two EuRoC sensor.yaml, two ROS camera_info files, "
                  "or stereo_calib's intrinsics.yml and extrinsics.yml); supported formats: " +
                  supportedRigFormats(),
              why);
}

// One file of a pair: its partner is beside it (`a` <-> `b` in the file's or its folder's name);
// the pair is read in the order a, b.
std::optional<RigFile> readWithPartner(const std::string& path, const char* a, const char* b,
                                       const std::string& what, const std::string& usage,
                                       const RigReadOptions& o, RigReadInfo* info,
                                       std::string* why) {
  std::string other = partner(path, a, b);
  bool first = true;
  if (other.empty()) {
    other = partner(path, b, a);
    first = false;
  }
  if (other.empty() || !isFile(other))
    return fail(path + ": " + what + (other.empty() ? "" : " (" + other + ": cannot open)") + "; " +
                    kRigNeedsBothFiles + ": " + usage,
                why);
  return first ? readPair(path, other, o, info, why) : readPair(other, path, o, info, why);
}

std::optional<RigFile> readOne(const std::string& path, const RigReadOptions& o, RigReadInfo* info,
                               std::string* why) {
  const auto y = loadYaml(path, why);
  if (!y) {
    if (info && isFile(path)) info->unrecognised = true;
    return std::nullopt;
  }
  const YAML::Node& r = y->root;
  if (isOwn(r)) return readOwn(path, o, info, why);
  if (isKalibr(r)) {
    auto p = readKalibr(*y, o, why);
    return p ? finish(*p, o, info, why) : std::nullopt;
  }
  if (isOrbSlam3(r)) {
    auto p = readOrbSlam3(*y, why);
    return p ? finish(*p, o, info, why) : std::nullopt;
  }
  if (isOrbSlam2(r)) {
    auto p = readOrbSlam2(*y, why);
    return p ? finish(*p, o, info, why) : std::nullopt;
  }
  if (isOpenCvStereo(r)) {
    auto p = readOpenCvStereo(*y, why);
    return p ? finish(*p, o, info, why) : std::nullopt;
  }
  if (isStereoCalibIntrinsics(r) || isStereoCalibExtrinsics(r))
    return readWithPartner(path, "intrinsics", "extrinsics",
                           "an OpenCV stereo_calib file without its partner",
                           "intrinsics.yml,extrinsics.yml", o, info, why);
  if (isEurocSensor(r))
    return readWithPartner(path, "cam0", "cam1",
                           "an EuRoC sensor.yaml describes one camera and its partner (cam0/cam1) "
                           "is not beside it",
                           "cam0/sensor.yaml,cam1/sensor.yaml", o, info, why);
  if (isRosCameraInfo(r))
    return readWithPartner(path, "left", "right",
                           "a ROS camera_info file describes one camera and its partner "
                           "(left/right) is not beside it",
                           "left.yaml,right.yaml", o, info, why);
  if (info) info->unrecognised = true;
  return fail(
      path + ": not a rig file of any supported format (supported: " + supportedRigFormats() + ")",
      why);
}

std::optional<RigFile> readFolder(const std::string& dir, const RigReadOptions& o,
                                  RigReadInfo* info, std::string* why) {
  const fs::path d(dir);
  auto both = [&](const fs::path& a, const fs::path& b) {
    return isFile(a.string()) && isFile(b.string());
  };
  for (const fs::path& base : {d / "mav0", d})
    if (both(base / "cam0" / "sensor.yaml", base / "cam1" / "sensor.yaml"))
      return readPair((base / "cam0" / "sensor.yaml").string(),
                      (base / "cam1" / "sensor.yaml").string(), o, info, why);
  if (both(d / "left.yaml", d / "right.yaml"))
    return readPair((d / "left.yaml").string(), (d / "right.yaml").string(), o, info, why);
  if (both(d / "intrinsics.yml", d / "extrinsics.yml"))
    return readPair((d / "intrinsics.yml").string(), (d / "extrinsics.yml").string(), o, info, why);
  if (isFile((d / "rig.yaml").string())) return readOne((d / "rig.yaml").string(), o, info, why);
  std::vector<std::string> chains;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(d, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.rfind("camchain", 0) == 0) chains.push_back(e.path().string());
  }
  if (chains.size() == 1) return readOne(chains[0], o, info, why);
  return fail(dir +
                  ": folder without a rig (looked for mav0/cam0+cam1/sensor.yaml, "
                  "cam0+cam1/sensor.yaml, left.yaml+right.yaml, intrinsics.yml+extrinsics.yml, "
                  "rig.yaml, one camchain*.yaml)",
              why);
}

}  // namespace

std::string supportedRigFormats() {
  return "nbv rig file (rig.yaml), EuRoC sensor.yaml pair (cam0,cam1), Kalibr camchain, ROS "
         "camera_info pair (left,right), ORB-SLAM2 stereo settings, ORB-SLAM3 stereo settings (1.0 "
         "and older layouts), OpenCV stereo file (K1 D1 K2 D2 R T), OpenCV stereo_calib "
         "intrinsics.yml + extrinsics.yml";
}

double rotationAngleDeg(const cv::Mat& R) {
  cv::Mat r;
  if (R.total() == 3)
    R.reshape(1, 3).convertTo(r, CV_64F);
  else
    cv::Rodrigues(R, r);
  return cv::norm(r) * 180.0 / kPi;
}

std::optional<RigFile> rigFromCameraInfo(const CameraInfoValues& left,
                                         const CameraInfoValues& right,
                                         const std::vector<std::string>& source,
                                         const RigReadOptions& options, RigReadInfo* info,
                                         std::string* why) {
  const std::string files = join(source);
  Pair p("ROS CameraInfo pair (bag)", source);
  StereoModel& m = p.model;
  const CameraInfoValues* cams[2] = {&left, &right};
  for (int i = 0; i < 2; ++i) {
    const CameraInfoValues& c = *cams[i];
    const std::string which = i == 0 ? "left" : "right";
    if (c.K[0] == 0.0 && c.K[4] == 0.0)
      return fail(files + ": the " + which + " CameraInfo holds no calibration (K is zero)", why);
    if (c.width <= 0 || c.height <= 0)
      return fail(files + ": the " + which + " CameraInfo has no image size", why);
    (i == 0 ? m.K1 : m.K2) = cv::Mat(3, 3, CV_64F, const_cast<double*>(c.K)).clone();
    (i == 0 ? m.R1 : m.R2) = cv::Mat(3, 3, CV_64F, const_cast<double*>(c.R)).clone();
    (i == 0 ? m.P1 : m.P2) = cv::Mat(3, 4, CV_64F, const_cast<double*>(c.P)).clone();
    cv::Mat D = c.D.empty() ? cv::Mat::zeros(1, 5, CV_64F) : cv::Mat(c.D, true).reshape(1, 1);
    (i == 0 ? m.D1 : m.D2) = D;
  }
  DistortionModel d[2] = {DistortionModel::RadTan, DistortionModel::RadTan};
  for (int i = 0; i < 2; ++i) {
    const std::string& name = cams[i]->distortion_model;
    if (name.empty()) continue;
    const auto dm = parseDistortionModel(name);
    if (!dm)
      return fail(files + ": unknown distortion model '" + name +
                      "' (supported: plumb_bob, rational_polynomial, equidistant)",
                  why);
    d[i] = *dm;
  }
  if (d[0] != d[1]) return fail(files + ": the two cameras' distortion models differ", why);
  if (left.width != right.width || left.height != right.height)
    return fail(files + ": the two cameras' image sizes differ", why);
  m.distortion = d[0];
  if (std::abs(m.P2.at<double>(0, 3)) < std::abs(m.P1.at<double>(0, 3)))
    return fail(files + ": the left CameraInfo's P has the larger Tx: left and right swapped?",
                why);
  if (!(m.P2.at<double>(0, 0) > 0.0) || !(m.P2.at<double>(1, 1) > 0.0))
    return fail(files + ": the right CameraInfo's P has no focal length", why);
  p.size = cv::Size(left.width, left.height);
  fromRectification(&m);
  return finish(p, options, info, why);
}

bool isNbvRigFile(const std::string& path) {
  if (!isFile(path)) return false;
  const auto y = loadYaml(path, nullptr);
  return y && isOwn(y->root);
}

std::optional<RigFile> readRig(const std::string& spec, const RigReadOptions& options,
                               RigReadInfo* info, std::string* why) {
  std::error_code ec;
  if (spec.empty()) return fail("no rig file given", why);
  if (!fs::exists(spec, ec) && spec.find(',') != std::string::npos) {
    const size_t comma = spec.find(',');
    const std::string a = spec.substr(0, comma), b = spec.substr(comma + 1);
    if (a.empty() || b.empty() || b.find(',') != std::string::npos)
      return fail(spec + ": a rig pair is two files: A,B", why);
    for (const std::string& f : {a, b})
      if (!isFile(f)) return fail(f + ": cannot open rig file", why);
    return readPair(a, b, options, info, why);
  }
  if (fs::is_directory(spec, ec)) return readFolder(spec, options, info, why);
  if (!isFile(spec)) return fail(spec + ": cannot open rig file", why);
  return readOne(spec, options, info, why);
}

}  // namespace nbv
