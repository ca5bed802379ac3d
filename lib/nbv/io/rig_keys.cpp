#include "nbv/io/rig_keys.hpp"

#include <array>
#include <cmath>
#include <utility>

namespace nbv {
namespace {

// The `calibration_sd` keys and their fields, in the order they are written.
template <class U>
auto calibrationSdFields(U& c) {
  using Entry = std::pair<const char*, decltype(&c.baseline_rel)>;
  return std::array<Entry, 6>{Entry{"baseline_rel", &c.baseline_rel},
                              Entry{"focal_rel", &c.focal_rel},
                              Entry{"principal_point_px", &c.principal_point_px},
                              Entry{"vertical_misalignment_px", &c.vertical_misalignment_px},
                              Entry{"horizontal_misalignment_px", &c.horizontal_misalignment_px},
                              Entry{"residual_distortion_px", &c.residual_distortion_px}};
}

}  // namespace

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

bool readCalibrationSd(const YAML::Node& node, CalibrationUncertainty* out, std::string* err) {
  if (!node.IsMap()) {
    if (err)
      *err =
          "key 'calibration_sd' must be a map of standard deviations (baseline_rel, "
          "focal_rel, principal_point_px, vertical_misalignment_px, "
          "horizontal_misalignment_px, residual_distortion_px)";
    return false;
  }
  CalibrationUncertainty c;
  for (const auto& [key, field] : calibrationSdFields(c))
    if (!readFiniteKey(node, key, "calibration_sd.", field, err)) return false;
  for (const auto& kv : node) {
    std::string key = "?";
    yamlText(kv.first, &key);
    bool known = false;
    for (const auto& [k, field] : calibrationSdFields(c)) known = known || key == k;
    if (!known) {
      if (err) *err = "unknown key 'calibration_sd." + key + "'";
      return false;
    }
  }
  if (!c.isValid("calibration_sd.", err)) return false;
  *out = c;
  return true;
}

void writeCalibrationSd(cv::FileStorage& fs, const CalibrationUncertainty& in) {
  CalibrationUncertainty c = in;
  fs << "calibration_sd"
     << "{";
  for (const auto& [key, field] : calibrationSdFields(c)) fs << key << *field;
  fs << "}";
}

}  // namespace nbv
