// Rig calibration files (lib/CONVENTIONS.md): OpenCV FileStorage YAML with image_width,
// image_height, focal_px, cx, cy, baseline_m, optionally the full stereo model and rms_px;
// written with FileStorage, read with the YAML reader (yaml_reader.hpp).
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "nbv/stereo/shared_errors.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Lens distortion models of a StereoModel (the rig file's `distortion_model` key).
///  - RadTan: OpenCV's radial-tangential model (Kalibr "radtan", EuRoC "radial-tangential", ROS
///    "plumb_bob" and "rational_polynomial"): D = (k1, k2, p1, p2[, k3[, k4, k5, k6 ...]]),
///    rectified with cv::stereoRectify.
///  - Equidistant: the Kannala-Brandt fisheye model (Kalibr "equidistant", ORB-SLAM3
///    "KannalaBrandt8", ROS "equidistant"): D = (k1, k2, k3, k4), theta_d = theta (1 + k1 theta^2 +
///    k2 theta^4 + k3 theta^6 + k4 theta^8), rectified with cv::fisheye::stereoRectify.
enum class DistortionModel { RadTan, Equidistant };

/// The rig file's name of a model: "radtan" or "equidistant".
const char* distortionModelName(DistortionModel model);
/// Parses a model name as the supported formats spell it (radtan, radial-tangential, plumb_bob,
/// rational_polynomial, equidistant, fisheye, KannalaBrandt8; case-insensitive). std::nullopt for
/// any other name.
std::optional<DistortionModel> parseDistortionModel(const std::string& name);

/// The full (unrectified) stereo model as OpenCV's stereoCalibrate/stereoRectify produce it.
struct StereoModel {
  cv::Mat K1, D1, K2, D2, R, T, R1, R2, P1, P2, Q;
  cv::Size image_size;
  DistortionModel distortion = DistortionModel::RadTan;  ///< the model of D1 and D2
  /// True when K1 D1 K2 D2 R T are present (enough to rectify).
  bool canRectify() const {
    return !K1.empty() && !D1.empty() && !K2.empty() && !D2.empty() && !R.empty() && !T.empty();
  }
};

struct RigFile {
  StereoRig rig;                     ///< the rectified model the pipeline uses
  std::optional<StereoModel> model;  ///< present when the file holds K1 D1 K2 D2 R T
  std::optional<double> rms_px;      ///< calibration RMS reprojection error, when known
  /// The calibration's standard deviations (the `calibration_sd` map), when the file states them.
  std::optional<CalibrationUncertainty> calibration_sd;
};

/// Reads a rig file. On failure returns std::nullopt and *why names the file and the problem.
/// Files of other formats, pairs "A,B" and folders go to readRig (io/foreign_rig.hpp) with its
/// default options: EuRoC sensor.yaml pairs, Kalibr camchains, ROS camera_info pairs, ORB-SLAM2/3
/// settings and OpenCV stereo_calib's intrinsics.yml/extrinsics.yml (a name prefix/suffix around
/// "intrinsics"/"extrinsics" is kept when finding the partner). The optional `distortion_model`
/// key (radtan, the default, or equidistant) names the model of D1 and D2; another name is
/// refused.
std::optional<RigFile> loadRigFile(const std::string& path, std::string* why);

/// Reads OpenCV stereo_calib output: intrinsics (M1 D1 M2 D2) and extrinsics (R T R1 R2 P1 P2 Q).
/// Rectified rig: focal_px = P1(0,0), cx = P1(0,2) + 0.5, cy = P1(1,2) + 0.5 (OpenCV puts pixel
/// centres at integers, nbv at i + 0.5), baseline_m = |P2(0,3) / P2(0,0)| in the units of T
/// (stereo_calib's default square size 1 gives board squares, not metres). The sample stores no
/// image size: image_width/image_height keys are used when either file has them, otherwise
/// `image_size` (e.g. a sequence's first image); without either the files are refused (the size
/// is never guessed from the principal point).
std::optional<RigFile> loadStereoCalibFiles(const std::string& intrinsics_path,
                                            const std::string& extrinsics_path, std::string* why,
                                            cv::Size image_size = {});

/// Largest rotation between the two cameras of a full stereo model (degrees).
constexpr double kMaxRigRotationDeg = 30.0;
/// The plausibility of a full model's R and T (when it has them): R a rotation (R^T R = I,
/// det +1) of at most kMaxRigRotationDeg and T mostly along x (|T_x| >= 0.9 |T|); baseline_m is
/// not compared (T may be in other units). False with *why naming the key.
bool checkPlausibleModel(const StereoModel& model, double baseline_m, std::string* why);

/// Writes a rig file (YAML). On failure returns false and *why names the file.
bool saveRigFile(const std::string& path, const RigFile& rig, std::string* why);

}  // namespace nbv
