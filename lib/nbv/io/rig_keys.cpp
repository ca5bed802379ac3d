#include "nbv/io/rig_keys.hpp"

#include <cmath>

namespace nbv {

bool readFiniteKey(const YAML::Node& node, const std::string& key, const std::string& prefix,
                   double* out, std::string* err) {
  if (!yamlNumber(yamlChild(node, key), out)) {
    if (err) *err = "missing or non-numeric key '" + prefix + key + "'";
    return false;
  }
  if (!std::isfinite(*out)) {
    if (err) *err = "key '" + prefix + key + "' is not finite";
    return false;
  }
  return true;
}

bool readRigKeys(const YAML::Node& node, const std::string& prefix, StereoRig* rig,
                 std::string* err) {
  double w = 0, h = 0;
  if (!readFiniteKey(node, "image_width", prefix, &w, err) ||
      !readFiniteKey(node, "image_height", prefix, &h, err) ||
      !readFiniteKey(node, "focal_px", prefix, &rig->focal_px, err) ||
      !readFiniteKey(node, "cx", prefix, &rig->cx, err) ||
      !readFiniteKey(node, "cy", prefix, &rig->cy, err) ||
      !readFiniteKey(node, "baseline_m", prefix, &rig->baseline_m, err))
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
