#include "nbv/io/rig_file.hpp"

#include <algorithm>

#include <array>
#include <cctype>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/yaml_reader.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/rig_keys.hpp"

namespace nbv {
namespace {

bool readMat(const YAML::Node& map, const char* key, cv::Mat* out) {
  return yamlMatrix(yamlChild(map, key), out) && !out->empty();
}

// The matrices of a stereo model (StereoModel or const StereoModel) by their key in a rig file.
template <class Model>
auto modelMatrices(Model& m) {
  using Entry = std::pair<const char*, decltype(&m.K1)>;
  return std::array<Entry, 11>{Entry{"K1", &m.K1}, Entry{"D1", &m.D1}, Entry{"K2", &m.K2},
                               Entry{"D2", &m.D2}, Entry{"R", &m.R},   Entry{"T", &m.T},
                               Entry{"R1", &m.R1}, Entry{"R2", &m.R2}, Entry{"P1", &m.P1},
                               Entry{"P2", &m.P2}, Entry{"Q", &m.Q}};
}

// An image side: a number that is an integer within 1..kMaxImageSide (1024.7 or 1e20 refused).
bool readSize(const YAML::Node& node, int* out) {
  double v = 0;
  return yamlNumber(node, &v) && toIntChecked(v, 1, kMaxImageSide, out);
}

}  // namespace

const char* distortionModelName(DistortionModel model) {
  return model == DistortionModel::Equidistant ? "equidistant" : "radtan";
}

std::optional<DistortionModel> parseDistortionModel(const std::string& name) {
  std::string n;
  for (char c : name) n += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (n == "radtan" || n == "radial-tangential" || n == "radial_tangential" || n == "plumb_bob" ||
      n == "rational_polynomial" || n == "pinhole")
    return DistortionModel::RadTan;
  if (n == "equidistant" || n == "fisheye" || n == "kannalabrandt8" || n == "kannala-brandt")
    return DistortionModel::Equidistant;
  return std::nullopt;
}

std::optional<RigFile> loadStereoCalibFiles(const std::string& intrinsics_path,
                                            const std::string& extrinsics_path, std::string* why,
                                            cv::Size image_size) {
  auto fail = [&](const std::string& file, const std::string& what) -> std::optional<RigFile> {
    if (why) *why = file + ": " + what;
    return std::nullopt;
  };
  try {
    if (!std::ifstream(intrinsics_path).good())
      return fail(intrinsics_path, "cannot open stereo_calib intrinsics file");
    const auto yi = readYamlFile(intrinsics_path, why, "rig file");
    if (!yi) return std::nullopt;
    if (!std::ifstream(extrinsics_path).good())
      return fail(extrinsics_path, "cannot open stereo_calib extrinsics file");
    const auto ye = readYamlFile(extrinsics_path, why, "rig file");
    if (!ye) return std::nullopt;
    const YAML::Node& fi = yi->root;
    const YAML::Node& fe = ye->root;
    StereoModel m;
    // stereo_calib writes M1 M2; other programs name the camera matrices K1 K2.
    const bool k_names = !yamlHas(fi, "M1") && yamlHas(fi, "K1");
    const std::pair<const char*, cv::Mat*> in[] = {{k_names ? "K1" : "M1", &m.K1},
                                                   {"D1", &m.D1},
                                                   {k_names ? "K2" : "M2", &m.K2},
                                                   {"D2", &m.D2}};
    for (const auto& [key, mat] : in)
      if (!readMat(fi, key, mat))
        return fail(intrinsics_path, std::string("missing matrix '") + key + "'");
    const std::pair<const char*, cv::Mat*> ex[] = {{"R", &m.R},   {"T", &m.T},   {"R1", &m.R1},
                                                   {"R2", &m.R2}, {"P1", &m.P1}, {"P2", &m.P2},
                                                   {"Q", &m.Q}};
    for (const auto& [key, mat] : ex)
      if (!readMat(fe, key, mat))
        return fail(extrinsics_path, std::string("missing matrix '") + key + "'");
    if (m.P1.rows != 3 || m.P1.cols != 4 || m.P2.rows != 3 || m.P2.cols != 4)
      return fail(extrinsics_path, "P1 and P2 must be 3x4");
    if (m.K1.rows != 3 || m.K1.cols != 3)
      return fail(intrinsics_path, std::string(k_names ? "K1" : "M1") + " must be 3x3");
    cv::Mat P1, P2;
    m.P1.convertTo(P1, CV_64F);
    m.P2.convertTo(P2, CV_64F);
    RigFile out;
    StereoRig& rig = out.rig;
    rig = rigFromProjections(P1, P2, cv::Size(rig.image_width, rig.image_height));
    if (!(rig.focal_px > 0.0)) return fail(extrinsics_path, "P1(0,0) (focal length) must be > 0");
    if (std::abs(P2.at<double>(1, 3)) > std::abs(P2.at<double>(0, 3)))
      return fail(extrinsics_path,
                  "vertical stereo (P2(1,3) dominates); nbv needs a horizontal rig");
    const YAML::Node w = yamlChild(yamlHas(fi, "image_width") ? fi : fe, "image_width");
    const YAML::Node h = yamlChild(yamlHas(fi, "image_height") ? fi : fe, "image_height");
    if (w.IsDefined() && h.IsDefined()) {
      if (!readSize(w, &rig.image_width) || !readSize(h, &rig.image_height))
        return fail(intrinsics_path, "image_width and image_height must be integers in 1.." +
                                         std::to_string(kMaxImageSide));
    } else if (image_size.width > 0 && image_size.height > 0) {
      rig.image_width = image_size.width;
      rig.image_height = image_size.height;
    } else {
      return fail(intrinsics_path, "no image size (stereo_calib files do not store one)");
    }
    m.image_size = cv::Size(rig.image_width, rig.image_height);
    std::string bad;
    if (!rig.isValid(&bad)) return fail(extrinsics_path, bad);
    out.model = m;
    return out;
  } catch (const std::exception& e) {
    return fail(intrinsics_path + " / " + extrinsics_path,
                std::string("corrupt YAML: ") + e.what());
  }
}

bool checkPlausibleModel(const StereoModel& m, double baseline_m, std::string* why) {
  auto fail = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (!m.canRectify()) return true;
  if (m.R.rows != 3 || m.R.cols != 3 || m.T.total() != 3) return fail("R must be 3x3 and T 3x1");
  cv::Mat R, T;
  m.R.convertTo(R, CV_64F);
  m.T.convertTo(T, CV_64F);
  T = T.reshape(1, 3);
  const double orth = cv::norm(R.t() * R - cv::Mat::eye(3, 3, CV_64F), cv::NORM_INF);
  if (!(orth < 1e-3) || !(cv::determinant(R) > 0.0))
    return fail("R is not a rotation (R^T R differs from I by " + std::to_string(orth) + ", det " +
                std::to_string(cv::determinant(R)) + ")");
  const double angle_deg =
      std::acos(std::clamp((cv::trace(R)[0] - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / kPi;
  if (angle_deg > kMaxRigRotationDeg)
    return fail("R turns one camera by " + std::to_string(angle_deg) + " deg against the other; " +
                "nbv needs a stereo rig of nearly parallel cameras (at most " +
                std::to_string(static_cast<int>(kMaxRigRotationDeg)) + " deg)");
  const double t = cv::norm(T);
  if (!(t > 0.0) || !(std::abs(T.at<double>(0)) >= 0.9 * t))
    return fail("T is not along the cameras' x axis (T = [" + std::to_string(T.at<double>(0)) +
                ", " + std::to_string(T.at<double>(1)) + ", " + std::to_string(T.at<double>(2)) +
                "]); nbv needs a horizontal rig");
  (void)baseline_m;  // the units of T may differ from the rectified baseline's (stereo_calib)
  return true;
}

std::optional<RigFile> loadRigFile(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<RigFile> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  // Other formats, pairs "A,B" and folders: recognised by their content (foreign_rig.hpp); a
  // file the YAML reader refuses is reported as the reader sees it, with its line.
  if (!isNbvRigFile(path)) return readRig(path, RigReadOptions{}, nullptr, why);
  if (!std::ifstream(path).good()) return fail("cannot open rig file");
  try {
    const auto y = readYamlFile(path, why, "rig file");
    if (!y) return std::nullopt;
    const YAML::Node& fs = y->root;
    RigFile out;
    StereoRig& rig = out.rig;
    std::string keys_why;
    if (!readRigKeys(fs, "", &rig, &keys_why)) return fail(keys_why);
    std::string bad;
    if (!checkPlausibleRig(rig, &bad)) return fail(bad);
    StereoModel m;
    m.image_size = cv::Size(rig.image_width, rig.image_height);
    for (const auto& [key, mat] : modelMatrices(m)) readMat(fs, key, mat);
    if (yamlHas(fs, "distortion_model")) {
      std::string name = "(not a name)";
      if (yamlIsString(fs["distortion_model"])) yamlText(fs["distortion_model"], &name);
      const auto dm = parseDistortionModel(name);
      if (!dm)
        return fail("unknown distortion_model '" + name + "' (supported: radtan, equidistant)");
      m.distortion = *dm;
    }
    if (m.canRectify() && !checkPlausibleModel(m, rig.baseline_m, &bad)) return fail(bad);
    if (m.canRectify()) out.model = m;
    double rms = 0;
    if (yamlNumber(yamlChild(fs, "rms_px"), &rms)) out.rms_px = rms;
    if (yamlHas(fs, "calibration_sd")) {
      CalibrationUncertainty c;
      if (!readCalibrationSd(yamlChild(fs, "calibration_sd"), &c, &bad)) return fail(bad);
      out.calibration_sd = c;
    }
    return out;
  } catch (const std::exception& e) {
    return fail(std::string("corrupt YAML: ") + e.what());
  }
}

bool saveRigFile(const std::string& path, const RigFile& in, std::string* why) {
  try {
    cv::FileStorage fs(
        ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    const StereoRig& rig = in.rig;
    writeRigKeys(fs, rig);
    if (in.model) {
      const StereoModel& m = *in.model;
      for (const auto& [key, mat] : modelMatrices(m))
        if (!mat->empty()) fs << key << *mat;
      fs << "distortion_model" << distortionModelName(m.distortion);
    }
    if (in.rms_px) fs << "rms_px" << *in.rms_px;
    if (in.calibration_sd) {
      writeCalibrationSd(fs, *in.calibration_sd);
    }
    return writeFileAtomic(path, fs.releaseAndGetString(), why);
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
}

}  // namespace nbv
