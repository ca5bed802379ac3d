// Stereo calibration from pairs of board images with OpenCV calib3d: per-camera intrinsics,
// stereo extrinsics, rectification, and the rectified rig (f, cx, cy, b) the pipeline uses.
#pragma once

#include <atomic>

#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/calib/board.hpp"
#include "nbv/io/rig_file.hpp"

namespace nbv::calib {

/// Expands each item: a glob pattern (with * ? or [) becomes its sorted matches (none is an
/// error naming the pattern); anything else is taken as a file name. std::nullopt with *why.
std::optional<std::vector<std::string>> expandImageList(const std::vector<std::string>& items,
                                                        std::string* why);

/// One stereo view: the images and the names they came from (for reports).
struct StereoImages {
  std::string left_name, right_name;
  cv::Mat left, right;
};

/// Most stereo pairs a calibration takes: OpenCV's calibration costs grow with the cube of the
/// views (200 pairs ran for minutes inside one library call, where a signal cannot stop it) and
/// every image is held in memory. More are refused (give a spread subset).
constexpr std::size_t kMaxCalibrationPairs = 100;

/// Pairs the i-th left file with the i-th right file and reads them (8-bit gray). Errors (with
/// *why): lists of different lengths, an empty list, an unreadable image or one smaller than
/// kMinImageSide px per side (naming it), more than kMaxCalibrationPairs
/// pairs; every image through the one image reader (readImage: its header checked first).
std::optional<std::vector<StereoImages>> loadStereoPairs(const std::vector<std::string>& left,
                                                         const std::vector<std::string>& right,
                                                         std::string* why);

struct CalibrationOptions {
  DetectOptions detect;
  int min_views = 3;          ///< usable pairs required (OpenCV needs >= 2; 3 constrains f, b)
  int min_common_points = 8;  ///< board points seen in both images for a pair to count
  /// Distortion model: k1 k2 p1 p2 (k3 fixed at 0 unless fix_k3 is false).
  bool fix_k3 = true;
  bool zero_tangent = false;  ///< fix p1 = p2 = 0
  /// A view whose stereo RMS exceeds max(outlier_factor * median, outlier_floor_px) is rejected
  /// and the calibration is run again once without it. outlier_factor <= 0 disables this.
  double outlier_factor = 3.0;
  double outlier_floor_px = 1.0;
  /// stereoRectify's alpha: -1 OpenCV's default scaling, 0 only valid pixels, 1 all pixels.
  double rectify_alpha = -1.0;
  bool isValid(std::string* why = nullptr) const;
};

/// What happened to one pair.
struct ViewReport {
  std::string left_name, right_name;
  bool used = false;
  std::string reason;   ///< why it was rejected (empty when used)
  int points = 0;       ///< board points seen in both images
  double rms_px = 0.0;  ///< stereo reprojection RMS of this view (used views)
};

struct CalibrationResult {
  RigFile rig;  ///< rectified rig + full model + rms_px, ready to save
  cv::Size image_size;
  double rms_px = 0.0;       ///< overall stereo reprojection RMS (both cameras), pixels
  double rms_left_px = 0.0;  ///< mono calibration RMS of each camera
  double rms_right_px = 0.0;
  /// Mean epipolar error: |x_R^T F x_L| distances of each undistorted point to the other's
  /// epipolar line, summed over both images (as OpenCV's stereo_calib sample reports it), pixels.
  double epipolar_px = 0.0;
  int views_used = 0;
  std::vector<ViewReport> views;  ///< one per input pair, in input order
};

/// Progress messages (one line each) for the app to print; may be empty.
using ProgressFn = std::function<void(const std::string&)>;

/// The remedy calibrateStereo's message ends with for a left/right-swapped rig (the app adds the
/// options that give the two image lists).
inline constexpr char kSwapLeftRight[] = "swap the left and right images";

/// Calibrates the rig. Model (OpenCV calib3d): each camera projects a board point X_b seen in
/// view i as x = K dist(R_i X_b + t_i) (calibrateCamera); the right camera relates to the left by
/// X_R = R X_L + T (stereoCalibrate, refining both intrinsics); stereoRectify gives the rectified
/// P1 = [f 0 cx' 0; 0 f cy' 0; 0 0 1], P2 = [f 0 cx' -f b; ...]. The rectified rig written is
///   focal_px = P1(0,0), cx = P1(0,2) + 0.5, cy = P1(1,2) + 0.5, baseline_m = |P2(0,3) / P2(0,0)|
/// (+0.5: OpenCV puts pixel centres at integers, nbv at i + 0.5), b in the board's unit.
/// Failures (std::nullopt, *why): no board in any pair, fewer usable views than min_views,
/// image sizes that differ, a vertical or left/right-swapped rig. When *stop becomes true the
/// board detection (between pairs) and the calibration (between its passes) stop, with *why
/// saying how far it got: an interrupted calibration gives no rig.
std::optional<CalibrationResult> calibrateStereo(const std::vector<StereoImages>& views,
                                                 const BoardSpec& board,
                                                 const CalibrationOptions& options,
                                                 std::string* why, const ProgressFn& progress = {},
                                                 const std::atomic<bool>* stop = nullptr);

/// Human-readable report of a calibration (views used and rejected with reasons, RMS overall
/// and per view, epipolar error, f and b).
std::string formatReport(const CalibrationResult& result);

}  // namespace nbv::calib
