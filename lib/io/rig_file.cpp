#include "io/rig_file.hpp"

#include <fstream>

namespace nbv {
namespace {

bool readMat(const cv::FileNode& node, cv::Mat* out) {
  if (node.empty() || !node.isMap()) return false;
  node >> *out;
  return !out->empty();
}

}  // namespace

std::optional<RigFile> loadRigFile(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<RigFile> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  if (!std::ifstream(path).good()) return fail("cannot open rig file");
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return fail("not a readable OpenCV YAML file");
    RigFile out;
    StereoRig& rig = out.rig;
    const char* keys[] = {"image_width", "image_height", "focal_px", "cx", "cy", "baseline_m"};
    for (const char* key : keys)
      if (fs[key].empty() || (!fs[key].isReal() && !fs[key].isInt()))
        return fail(std::string("missing or non-numeric key '") + key + "'");
    rig.image_width = static_cast<int>(fs["image_width"]);
    rig.image_height = static_cast<int>(fs["image_height"]);
    rig.focal_px = static_cast<double>(fs["focal_px"]);
    rig.cx = static_cast<double>(fs["cx"]);
    rig.cy = static_cast<double>(fs["cy"]);
    rig.baseline_m = static_cast<double>(fs["baseline_m"]);
    std::string bad;
    if (!rig.isValid(&bad)) return fail(bad);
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
    if (m.canRectify()) out.model = m;
    if (!fs["rms_px"].empty()) out.rms_px = static_cast<double>(fs["rms_px"]);
    return out;
  } catch (const cv::Exception& e) {
    return fail(std::string("corrupt YAML: ") + e.what());
  }
}

bool saveRigFile(const std::string& path, const RigFile& in, std::string* why) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      if (why) *why = path + ": cannot open for writing";
      return false;
    }
    const StereoRig& rig = in.rig;
    fs << "image_width" << rig.image_width << "image_height" << rig.image_height;
    fs << "focal_px" << rig.focal_px << "cx" << rig.cx << "cy" << rig.cy;
    fs << "baseline_m" << rig.baseline_m;
    if (in.model) {
      const StereoModel& m = *in.model;
      const std::pair<const char*, const cv::Mat*> mats[] = {
          {"K1", &m.K1}, {"D1", &m.D1}, {"K2", &m.K2}, {"D2", &m.D2}, {"R", &m.R}, {"T", &m.T},
          {"R1", &m.R1}, {"R2", &m.R2}, {"P1", &m.P1}, {"P2", &m.P2}, {"Q", &m.Q}};
      for (const auto& [key, mat] : mats)
        if (!mat->empty()) fs << key << *mat;
    }
    if (in.rms_px) fs << "rms_px" << *in.rms_px;
    return true;
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
}

}  // namespace nbv
