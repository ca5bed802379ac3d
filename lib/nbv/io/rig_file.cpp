#include "nbv/io/rig_file.hpp"

#include <cctype>
#include "nbv/io/atomic_file.hpp"
#include "nbv/io/yaml_guard.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/rig_keys.hpp"

namespace nbv {
namespace {

bool readMat(const cv::FileNode& node, cv::Mat* out) {
  if (node.empty() || !node.isMap()) return false;
  node >> *out;
  return !out->empty();
}

// An image side: a number that is an integer within 1..kMaxImageSide (1024.7 or 1e20 refused).
bool readSize(const cv::FileNode& node, int* out) {
  if (node.empty() || (!node.isInt() && !node.isReal())) return false;
  return toIntChecked(static_cast<double>(node), 1, kMaxImageSide, out);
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
    cv::FileStorage fi, fe;
    if (!std::ifstream(intrinsics_path).good())
      return fail(intrinsics_path, "cannot open stereo_calib intrinsics file");
    if (!openYamlFile(intrinsics_path, &fi, why)) return std::nullopt;
    if (!std::ifstream(extrinsics_path).good())
      return fail(extrinsics_path, "cannot open stereo_calib extrinsics file");
    if (!openYamlFile(extrinsics_path, &fe, why)) return std::nullopt;
    StereoModel m;
    const std::pair<const char*, cv::Mat*> in[] = {
        {"M1", &m.K1}, {"D1", &m.D1}, {"M2", &m.K2}, {"D2", &m.D2}};
    for (const auto& [key, mat] : in)
      if (!readMat(fi[key], mat))
        return fail(intrinsics_path, std::string("missing matrix '") + key + "'");
    const std::pair<const char*, cv::Mat*> ex[] = {{"R", &m.R},   {"T", &m.T},   {"R1", &m.R1},
                                                   {"R2", &m.R2}, {"P1", &m.P1}, {"P2", &m.P2},
                                                   {"Q", &m.Q}};
    for (const auto& [key, mat] : ex)
      if (!readMat(fe[key], mat))
        return fail(extrinsics_path, std::string("missing matrix '") + key + "'");
    if (m.P1.rows != 3 || m.P1.cols != 4 || m.P2.rows != 3 || m.P2.cols != 4)
      return fail(extrinsics_path, "P1 and P2 must be 3x4");
    if (m.K1.rows != 3 || m.K1.cols != 3) return fail(intrinsics_path, "M1 must be 3x3");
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
    const cv::FileNode w = !fi["image_width"].empty() ? fi["image_width"] : fe["image_width"];
    const cv::FileNode h = !fi["image_height"].empty() ? fi["image_height"] : fe["image_height"];
    if (!w.empty() && !h.empty()) {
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

std::optional<RigFile> loadRigFile(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<RigFile> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  // Other formats, pairs "A,B" and folders: recognised by their content (foreign_rig.hpp). A
  // single file that matches no format and that the strict YAML guard refuses (yaml_guard.hpp:
  // several documents, an empty key, an oversized or binary file) is reported as the guard sees
  // it, with its line.
  if (!isNbvRigFile(path)) {
    std::string foreign_why;
    RigReadInfo info;
    auto rig = readRig(path, RigReadOptions{}, &info, &foreign_why);
    if (!rig && info.unrecognised) {
      cv::FileStorage probe;
      openYamlFile(path, &probe, &foreign_why);
    }
    if (!rig && why) *why = foreign_why;
    return rig;
  }
  if (!std::ifstream(path).good()) return fail("cannot open rig file");
  try {
    cv::FileStorage fs;
    if (!openYamlFile(path, &fs, why)) return std::nullopt;
    RigFile out;
    StereoRig& rig = out.rig;
    std::string keys_why;
    if (!readRigKeys(fs.root(), "", &rig, &keys_why)) return fail(keys_why);
    std::string bad;
    if (!checkPlausibleRig(rig, &bad)) return fail(bad);
    StereoModel m;
    m.image_size = cv::Size(rig.image_width, rig.image_height);
    readMat(fs["K1"], &m.K1);
    readMat(fs["D1"], &m.D1);
    readMat(fs["K2"], &m.K2);
    readMat(fs["D2"], &m.D2);
    readMat(fs["R"], &m.R);
    readMat(fs["T"], &m.T);
    readMat(fs["R1"], &m.R1);
    readMat(fs["R2"], &m.R2);
    readMat(fs["P1"], &m.P1);
    readMat(fs["P2"], &m.P2);
    readMat(fs["Q"], &m.Q);
    if (!fs["distortion_model"].empty()) {
      const std::string name = fs["distortion_model"].isString()
                                   ? static_cast<std::string>(fs["distortion_model"])
                                   : std::string("(not a name)");
      const auto dm = parseDistortionModel(name);
      if (!dm)
        return fail("unknown distortion_model '" + name + "' (supported: radtan, equidistant)");
      m.distortion = *dm;
    }
    if (m.canRectify()) out.model = m;
    if (!fs["rms_px"].empty()) out.rms_px = static_cast<double>(fs["rms_px"]);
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
      const std::pair<const char*, const cv::Mat*> mats[] = {
          {"K1", &m.K1}, {"D1", &m.D1}, {"K2", &m.K2}, {"D2", &m.D2}, {"R", &m.R}, {"T", &m.T},
          {"R1", &m.R1}, {"R2", &m.R2}, {"P1", &m.P1}, {"P2", &m.P2}, {"Q", &m.Q}};
      for (const auto& [key, mat] : mats)
        if (!mat->empty()) fs << key << *mat;
      fs << "distortion_model" << distortionModelName(m.distortion);
    }
    if (in.rms_px) fs << "rms_px" << *in.rms_px;
    return writeFileAtomic(path, fs.releaseAndGetString(), why);
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
}

}  // namespace nbv
