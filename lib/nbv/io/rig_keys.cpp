#include "nbv/io/rig_keys.hpp"

#include <cmath>

#include "nbv/io/yaml_guard.hpp"

namespace nbv {
namespace {

bool readFinite(const cv::FileNode& node, const char* key, const std::string& prefix, double* out,
                std::string* err) {
  const cv::FileNode n = node[key];
  if (n.empty() || (!n.isReal() && !n.isInt())) {
    if (err) *err = "missing or non-numeric key '" + prefix + key + "'";
    return false;
  }
  *out = static_cast<double>(n);
  if (!std::isfinite(*out)) {
    if (err) *err = "key '" + prefix + key + "' is not finite";
    return false;
  }
  return true;
}

}  // namespace

bool readRigKeys(const cv::FileNode& node, const std::string& prefix, StereoRig* rig,
                 std::string* err) {
  double w = 0, h = 0;
  if (!readFinite(node, "image_width", prefix, &w, err) ||
      !readFinite(node, "image_height", prefix, &h, err) ||
      !readFinite(node, "focal_px", prefix, &rig->focal_px, err) ||
      !readFinite(node, "cx", prefix, &rig->cx, err) ||
      !readFinite(node, "cy", prefix, &rig->cy, err) ||
      !readFinite(node, "baseline_m", prefix, &rig->baseline_m, err))
    return false;
  if (!toIntChecked(w, 1, kMaxImageSide, &rig->image_width) ||
      !toIntChecked(h, 1, kMaxImageSide, &rig->image_height)) {
    if (err)
      *err = prefix + "image_width and " + prefix + "image_height must be integers in 1.." +
             std::to_string(kMaxImageSide);
    return false;
  }
  return true;
}

void writeRigKeys(cv::FileStorage& fs, const StereoRig& rig) {
  fs << "image_width" << rig.image_width << "image_height" << rig.image_height;
  fs << "focal_px" << rig.focal_px << "cx" << rig.cx << "cy" << rig.cy;
  fs << "baseline_m" << rig.baseline_m;
}

}  // namespace nbv
