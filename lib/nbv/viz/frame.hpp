// Annotated stereo frames for `nbv run` / `nbv replay`: detected tags outlined on each image with
// their id and the integer-pixel coordinate of eq. (1), rejected detections in another colour with
// the reason, and the left | right pair composed with the top-down map and a caption line.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "nbv/viz/png.hpp"

namespace nbv::viz {

/// One detected tag on one image.
struct TagAnnotation {
  int id = 0;
  std::array<cv::Point2d, 4> corners{};  ///< image pixels, in the detector's order
  cv::Point2d centre{0, 0};              ///< detected centre, image pixels
  /// The coordinate of eq. (1) this detection gives: x = quantize(u) - cx (an integer + 0.5
  /// pixel centre, relative to the principal point).
  double x_quantized = 0.0;
  bool accepted = true;  ///< used as a measurement; false: shown in the rejection colour
  std::string note;      ///< why it was rejected (or any remark), drawn under the label
};

/// Colours of accepted and rejected detections (BGR).
inline const cv::Scalar kAcceptedColor{60, 200, 40};
inline const cv::Scalar kRejectedColor{40, 40, 230};

/// A BGR copy of img (CV_8UC1 / CV_8UC3 / CV_8UC4, or 16-bit scaled to 8 bits) with every tag
/// outlined, its centre marked and labelled "id N" and "x=..." (accepted, green) or in red with
/// the note (rejected). Same size as the input; an empty input gives an empty image.
cv::Mat annotateImage(const cv::Mat& gray_or_bgr, const std::vector<TagAnnotation>& tags);

/// One video frame: left | right side by side on top (the right image resized to the left's
/// height if they differ), the map beside them scaled to that height, and a caption bar along
/// the bottom (frame number, pose, ...). Empty inputs become grey "no image" panels (an empty map
/// is left out). If max_width > 0 and the result is wider, it is scaled down to that width.
cv::Mat composeFrame(const cv::Mat& left_annotated, const cv::Mat& right_annotated,
                     const cv::Mat& map, const std::string& caption, int max_width = 0);

}  // namespace nbv::viz
