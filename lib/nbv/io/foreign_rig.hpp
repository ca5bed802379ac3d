// Stereo calibrations as other tools write them, read into nbv's rig (RigFile): the format is
// recognised from the content, the cameras' model is rectified (cv::stereoRectify, or
// cv::fisheye::stereoRectify for the equidistant model) and the result is checked for
// plausibility. Supported:
//   - nbv's own rig file (image_width, image_height, focal_px, cx, cy, baseline_m[, K1 ... Q,
//     distortion_model]), read by loadRigFile;
//   - EuRoC / ASL mav0/cam0/sensor.yaml + mav0/cam1/sensor.yaml (T_BS, intrinsics [fu fv cu cv],
//     distortion_model, distortion_coefficients, resolution [w h]). The left-to-right transform is
//     T_C1C0 = T_BS1^-1 T_BS0;
//   - a Kalibr camchain (camN with camera_model pinhole, intrinsics, distortion_model radtan or
//     equidistant, distortion_coeffs, resolution; camN.T_cn_cnm1 = T_CnCn-1, or, without it, each
//     camera's T_cam_imu: T_CjCi = T_Cj_imu T_Ci_imu^-1). A chain of more than two cameras uses
//     cam0 and cam1 unless RigReadOptions::cams names the pair, and says so;
//   - a ROS camera_info pair (left.yaml, right.yaml: image_width, image_height, camera_matrix,
//     distortion_model, distortion_coefficients, rectification_matrix, projection_matrix). The
//     rectification is used as given; with P2's Tx = -f' B the transform is R = R2^T R1,
//     T = R2^T (Tx / f', Ty / f', 0);
//   - ORB-SLAM2 stereo settings (Camera.fx fy cx cy, Camera.bf, Camera.width/height and, for
//     unrectified input, LEFT.K/D/R/P and RIGHT.K/D/R/P, used as ROS's);
//   - ORB-SLAM3 stereo settings, the layout of version 1.0 (Camera.type PinHole or KannalaBrandt8,
//     Camera1.* and Camera2.* intrinsics and distortion, Stereo.T_c1_c2 = T_C0C1; or Camera.type
//     Rectified with Stereo.b) and the older one (Camera.type, Camera.* and Camera2.*, Tlr = T_C0C1
//     as 3x4, Camera.bf cross-checked);
//   - an OpenCV stereo file written by another program: one file with K1 (or M1) D1 K2 D2 R T and
//     optionally R1 R2 P1 P2 Q and an image size (image_width/image_height, imageSize, image_size,
//     width/height);
//   - OpenCV's stereo_calib sample output (intrinsics.yml M1 D1 M2 D2, or K1 D1 K2 D2,
//   extrinsics.yml
//     R T R1 R2 P1 P2 Q), which has no image size and whose T is in board squares.
// The equidistant (fisheye) model is rectified by fisheyeRectification (fisheye_rectify.hpp): the
// raw focal length at the image centre, or the field of view RigReadOptions::fisheye_fov_deg.
// OpenCV FileStorage files (a "%YAML:1.0" first line, !!opencv-matrix maps, "key:[") and plain
// YAML are both read, by the one YAML reader (yaml_reader.hpp). All camera matrices use OpenCV's
// pixel convention (pixel i centred at i); the rig's cx, cy are in nbv's (i + 0.5), see
// lib/CONVENTIONS.md.
#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/io/rig_file.hpp"

namespace nbv {

/// How to read a rig when the file leaves something open.
struct RigReadOptions {
  /// Metres per unit of the file's translation (e.g. 0.001 for millimetres); 0: the file is in
  /// metres. Without it, a baseline outside [kMinBaselineM, kMaxBaselineM] is refused.
  double baseline_units_m = 0.0;
  /// stereo_calib only: the board's square size in metres (its T is in squares).
  double square_m = 0.0;
  /// The image size when the file has none (stereo_calib): e.g. the first image of a sequence.
  /// Called at most once, only when needed; std::nullopt: unknown (the file is then refused).
  std::function<std::optional<cv::Size>()> image_size;
  /// Multi-camera chains (Kalibr): the cameras of the pair, left then right (e.g. {2, 3});
  /// empty: cam0 and cam1 (with a warning when the chain has more).
  std::vector<int> cams;
  /// Fisheye (equidistant) rigs: the rectified images' horizontal field of view in degrees; 0:
  /// the rectified focal length is the raw one at the image centre.
  double fisheye_fov_deg = 0.0;
};

/// What readRig found, for `nbv rig` to print.
struct RigReadInfo {
  std::string format;              ///< e.g. "EuRoC sensor.yaml pair"
  std::vector<std::string> files;  ///< the files read
  double input_focal_px = 0.0;     ///< the left camera's fx as the file gives it
  double rotation_deg = 0.0;       ///< angle of the rotation between the two cameras
  std::vector<std::string> warnings;
  /// What else the reader understood, one line each (the cameras of a chain used, where the stereo
  /// transform came from, the raw principal point, the fisheye rectification): `nbv rig` prints
  /// them. Empty for the files older versions read (their output is unchanged).
  std::vector<std::string> notes;
  /// Set when reading failed because a single file's content is no rig of any format (not YAML,
  /// corrupt YAML, too large, not a map, or no format's keys), rather than a rig with a problem.
  bool unrecognised = false;
};

/// The remedies readRig's messages name, in terms of RigReadOptions (the app adds the options of
/// its own that give them): the square size of a stereo_calib file, the unit of a file not in
/// metres, the image size of a stereo_calib file, both files of a pair.
inline constexpr char kRigNeedsSquareSize[] = "give the board's square size in metres";
inline constexpr char kRigNeedsUnit[] = "give the file's unit in metres per unit";
inline constexpr char kRigNeedsImageSize[] = "give the image size";
inline constexpr char kRigNeedsBothFiles[] = "give both files";
inline constexpr char kRigNeedsCams[] = "choose the pair of cameras";
inline constexpr char kRigNeedsFov[] = "give a smaller field of view";

/// The supported formats, for messages: "nbv rig file, EuRoC sensor.yaml pair (...), ...".
std::string supportedRigFormats();

/// Reads a rig given as `spec`: a file, a pair "A,B" (EuRoC or ROS pair, stereo_calib's two
/// files, in either order for stereo_calib; left/cam0 first otherwise), or a folder holding one of
/// mav0/cam0+cam1/sensor.yaml, cam0+cam1/sensor.yaml, left.yaml+right.yaml, intrinsics.yml+
/// extrinsics.yml, rig.yaml or a single camchain*.yaml. A single EuRoC sensor.yaml finds its
/// partner in the sibling cam0/cam1 folder, a ROS left.yaml its right.yaml, a stereo_calib file
/// its partner. The returned RigFile holds the rectified rig and the full model with R1 R2 P1 P2,
/// ready for Rectifier::create. std::nullopt with *why naming the file and the problem otherwise
/// (unknown format, listing the supported ones; unknown distortion model, by name; missing or
/// non-numeric key; missing image size; implausible baseline; a model OpenCV cannot rectify).
std::optional<RigFile> readRig(const std::string& spec, const RigReadOptions& options,
                               RigReadInfo* info, std::string* why);

/// One camera's sensor_msgs/CameraInfo (a bag's, or a camera_info YAML's values): the raw K, D,
/// the rectification R and projection P of ROS's stereo calibration.
struct CameraInfoValues {
  int width = 0, height = 0;
  std::string distortion_model;  ///< plumb_bob, rational_polynomial, equidistant, ...
  std::vector<double> D;
  double K[9] = {}, R[9] = {}, P[12] = {};
};

/// The rig of a left/right CameraInfo pair, read as a ROS camera_info pair (the rectification used
/// as given; with P2's Tx = -f' B, R = R2^T R1, T = R2^T (Tx / f', Ty / f', 0)). `source` names
/// where the values came from (e.g. "RUN.bag /cam0/camera_info + /cam1/camera_info") in messages
/// and RigReadInfo::files. A CameraInfo without a calibration (K all zero) is refused.
std::optional<RigFile> rigFromCameraInfo(const CameraInfoValues& left,
                                         const CameraInfoValues& right,
                                         const std::vector<std::string>& source,
                                         const RigReadOptions& options, RigReadInfo* info,
                                         std::string* why);

/// True when `path` is a file in nbv's own rig format (a YAML map with focal_px): the files
/// loadRigFile reads itself rather than through readRig.
bool isNbvRigFile(const std::string& path);

/// The angle of a rotation matrix (or Rodrigues vector) in degrees.
double rotationAngleDeg(const cv::Mat& R);

}  // namespace nbv
