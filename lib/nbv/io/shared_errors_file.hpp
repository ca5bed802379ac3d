// The shared errors' deviations as a user or a recording states them (lib/CONVENTIONS.md,
// "Shared errors of a replay"; lib/doc/fusions.md "Where the uncertainty comes from"): the text of
// replay's --calibration-sd and --odometry-sd, and a recording's odometry.yaml (the drift
// deviations of the odometry that wrote its poses.csv).
#pragma once

#include <optional>
#include <string>

#include "nbv/stereo/shared_errors.hpp"

namespace nbv {

/// A recording's odometry drift deviations beside its poses.csv: SEQ/odometry.yaml.
constexpr const char* kSequenceOdometryFile = "odometry.yaml";

/// Parses a calibration uncertainty given as text:
///  - "none" or "0": nothing considered (all zero);
///  - "default": defaultCalibrationUncertainty();
///  - KEY=VALUE[,KEY=VALUE...] with the rig file's calibration_sd keys (baseline_rel, focal_rel,
///    principal_point_px, vertical_misalignment_px, horizontal_misalignment_px,
///    residual_distortion_px); a key not named is 0;
///  - otherwise a file: a YAML file (a rig file, for one) with a `calibration_sd` map.
/// False with *why naming the key or the file; *file_error tells a file that cannot be read or
/// holds no valid map (true) from a malformed value (false: a usage error).
bool parseCalibrationSdText(const std::string& text, CalibrationUncertainty* out, std::string* why,
                            bool* file_error);

/// The same for the odometry drift: "none" or "0"; KEY=VALUE[,...] with keys scale_drift
/// (relative, 0 .. 0.5) and heading_drift_deg_per_m (0 .. 90), unnamed keys 0; otherwise a file
/// with an `odometry_sd` map holding both keys (odometry.yaml's layout).
bool parseOdometrySdText(const std::string& text, OdometryUncertainty* out, std::string* why,
                         bool* file_error);

/// A bag recording's calibration deviations beside RUN.bag (its CameraInfo has no place for
/// them): RUN.calibration_sd.yaml, a YAML file with the `calibration_sd` map.
constexpr const char* kBagCalibrationSdSuffix = ".calibration_sd.yaml";
/// Writes a YAML file holding only the `calibration_sd` map. False with *why naming the file.
bool saveCalibrationSd(const std::string& path, const CalibrationUncertainty& calibration,
                       std::string* why);

/// Reads an odometry.yaml (its `odometry_sd` map, both keys required). std::nullopt with *why
/// naming the file and the key.
std::optional<OdometryUncertainty> loadOdometrySd(const std::string& path, std::string* why);
/// Writes an odometry.yaml. False with *why naming the file.
bool saveOdometrySd(const std::string& path, const OdometryUncertainty& odometry, std::string* why);

}  // namespace nbv
