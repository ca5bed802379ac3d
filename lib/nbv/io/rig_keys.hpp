// The YAML keys of nbv's rectified rig, read and written in one place: a rig file's top level
// and a scene's `rig` map hold the same six keys (lib/CONVENTIONS.md).
#pragma once

#include <opencv2/core/persistence.hpp>
#include <string>

#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Reads image_width, image_height (integers in 1..kMaxImageSide), focal_px, cx, cy and
/// baseline_m (finite numbers) from `node`. False with *err (why may be null) naming the key
/// as `prefix` + key; the rig's validity (isValid) is the caller's check.
bool readRigKeys(const cv::FileNode& node, const std::string& prefix, StereoRig* rig,
                 std::string* err);

/// Writes the same six keys, in that order, into the open map of `fs`.
void writeRigKeys(cv::FileStorage& fs, const StereoRig& rig);

}  // namespace nbv
