// The YAML keys of nbv's rectified rig, read and written in one place: a rig file's top level
// and a scene's `rig` map hold the same six keys (lib/CONVENTIONS.md).
#pragma once

#include <opencv2/core/persistence.hpp>
#include <string>

#include "nbv/io/yaml_reader.hpp"
#include "nbv/stereo/shared_errors.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Reads image_width, image_height (integers in 1..kMaxImageSide), focal_px, cx, cy and
/// baseline_m (finite numbers) from the map `node` (of readYamlFile). False with *err (may be
/// null) naming the key as `prefix` + key; the rig's validity (isValid) is the caller's check.
bool readRigKeys(const YAML::Node& node, const std::string& prefix, StereoRig* rig,
                 std::string* err);

/// Reads the number `key` of the map `node`: false with *err (may be null) naming `prefix` + key
/// when it is missing, not a number or not finite.
bool readFiniteKey(const YAML::Node& node, const std::string& key, const std::string& prefix,
                   double* out, std::string* err);

/// Writes the same six keys, in that order, into the open map of `fs`.
void writeRigKeys(cv::FileStorage& fs, const StereoRig& rig);

/// Reads a rig file's `calibration_sd` map `node` (lib/CONVENTIONS.md; every key required, no
/// other key): false with *err naming the key as "calibration_sd.KEY" and what is wrong
/// (missing, not a number, negative, too large).
bool readCalibrationSd(const YAML::Node& node, CalibrationUncertainty* out, std::string* err);

/// Writes the `calibration_sd` map into the open map of `fs`.
void writeCalibrationSd(cv::FileStorage& fs, const CalibrationUncertainty& c);

}  // namespace nbv
