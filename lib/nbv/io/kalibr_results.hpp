// Kalibr's calibration summary, <bagtag>-results-cam.txt (kalibr_calibrate_cameras): the
// standard deviations of its fit, read into the rectified rig's CalibrationUncertainty (a rig
// file's calibration_sd). The camchain.yaml beside it has the values, not their deviations.
// The file's layout, as Kalibr prints it (numpy arrays, which may wrap over lines):
//   cam0 (/topic):
//       type: <class '...'>
//       distortion: [k1 k2 ...] +- [sd ...]
//       projection: [fu fv pu pv] +- [sd ...]         (omni: [xi fu fv pu pv]; ds: [xi alpha ...])
//       reprojection error: [...] +- [...]
//   cam1 (...): ...
//   baseline T_1_0:
//       q: [x y z w] +- [sd about x, y, z (rad)]
//       t: [x y z] +- [sd (m)]
// Read: per eye fu, fv and their deviations, pu's and pv's, k1's (the first distortion
// coefficient: radtan's and equidistant's k1); the baseline |t| and the deviation of its length
// (t's deviations projected on t's direction), the rotation's deviation about x (pitch: vertical
// misalignment) and y (yaw). Mapped by calibrationUncertaintyOf (nbv/stereo/shared_errors.hpp),
// the rule nbv calibrate applies to its own fit.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "nbv/stereo/shared_errors.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Whether `text` is a Kalibr results-cam.txt (its first line "Calibration results").
bool isKalibrResults(const std::string& text);

/// The deviations of cameras cams[0] (left) and cams[1] (right; they must be consecutive, as
/// Kalibr's baselines are: T_{j}_{i} with j = i + 1) from the text of a results-cam.txt named
/// `name` in messages. std::nullopt with *why naming the file and what is missing or malformed.
std::optional<CalibrationFitDeviations> parseKalibrResults(const std::string& text,
                                                           const std::string& name,
                                                           const std::vector<int>& cams,
                                                           std::string* why);

/// The file at `path`, read (at most 1 MiB) and parsed, mapped onto the rectified rig. With
/// *warning: set when the file's baseline differs from the rig's by more than 1 % (the results
/// of another calibration than the camchain's?).
std::optional<CalibrationUncertainty> loadKalibrResults(const std::string& path,
                                                        const StereoRig& rectified,
                                                        const std::vector<int>& cams,
                                                        std::string* why,
                                                        std::string* warning = nullptr);

}  // namespace nbv
