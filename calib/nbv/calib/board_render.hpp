// Synthetic calibration images: a planar board seen by the virtual stereo rig, so that a
// calibration can be checked against a known truth. No OpenGL: a plane seen by a pinhole camera
// is a homography of the board, so each eye is drawn as exact sub-pixel polygons, supersampled.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/calib/board.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv::calib {

/// Pose of the board in the rig frame (x right, y down, z forward; origin midway between the
/// optical centres): X_rig = R_BtoRig X_board + p_BinRig.
struct BoardPose {
  cv::Matx33d R_BtoRig = cv::Matx33d::eye();
  cv::Vec3d p_BinRig{0.0, 0.0, 0.5};
};

struct RenderOptions {
  int supersample = 4;       ///< render at this factor and average down (anti-aliasing)
  double k1 = 0.0;           ///< radial distortion of both eyes (OpenCV's k1), 0 = pinhole
  double k2 = 0.0;           ///< radial distortion k2
  uint8_t background = 110;  ///< gray level around the board
  double noise_sigma = 0.0;  ///< additive Gaussian image noise, gray levels
  unsigned noise_seed = 1;   ///< seed of that noise
  bool isValid(std::string* why = nullptr) const;
};

/// The camera matrix of one eye in OpenCV's pixel convention (pixel centres at integers):
///   K = [[f, 0, cx - 0.5], [0, f, cy - 0.5], [0, 0, 1]]
/// where the rig's cx, cy follow nbv's convention (pixel i covers [i, i+1)).
cv::Matx33d cameraMatrixCv(const StereoRig& rig);

/// Renders one eye (left at rig x = -b/2, right at +b/2; parallel axes), 8-bit gray of the rig's
/// image size. With k1 = k2 = 0 the image of board point X is exactly
///   u ~ K (R_BtoRig X + p_BinRig - c_eye),  c_eye = (eyeOffset(rig, eye), 0, 0);
/// with distortion, the normalized point (x, y) is first scaled by 1 + k1 r^2 + k2 r^4.
cv::Mat renderBoardEye(const StereoRig& rig, const BoardSpec& board, const BoardPose& pose, Eye eye,
                       const RenderOptions& options = {});

/// Ideal (distortion-free) projection of board point X into an eye, OpenCV pixel convention.
/// False when behind the camera.
bool projectBoardPoint(const StereoRig& rig, const BoardPose& pose, Eye eye,
                       const cv::Point3d& X_board, cv::Point2d* px);

struct PoseSamplerOptions {
  double fill_min = 0.35;      ///< board width / image width at the nearest ...
  double fill_max = 0.7;       ///< ... and farthest sampled distance
  double max_tilt_deg = 40.0;  ///< rotation about the board's X and Y axes, each up to this
  double max_roll_deg = 20.0;  ///< rotation about the optical axis, up to this
  /// Fraction of the board that must project inside both images (1 = whole board, with a margin).
  double min_visible = 1.0;
  double margin_px = 8.0;  ///< keep the board this far from the image edges
};

/// Draws `count` random board poses that the rig sees (deterministic for a seed). The tilt axes
/// alternate so that the set constrains the focal length well.
std::vector<BoardPose> sampleBoardPoses(const StereoRig& rig, const BoardSpec& board, int count,
                                        unsigned seed, const PoseSamplerOptions& options = {});

}  // namespace nbv::calib
