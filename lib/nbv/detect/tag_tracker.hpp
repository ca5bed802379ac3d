// Detection in the neighbourhood of the tags seen in the previous frame. Between two observations
// the camera moves at most a step (0.1 mm by default), so every tag stays within a few pixels of
// where it was: the detector runs on small windows around the previous detections instead of the
// whole image, with a full-image detection every few frames (to find new tags) and whenever a
// tracked tag is not found again.
#pragma once

#include <map>
#include <opencv2/core.hpp>
#include <optional>
#include <vector>

#include "nbv/detect/apriltag_detector.hpp"

namespace nbv {

struct TrackerOptions {
  bool enabled = true;  ///< false: always detect on the whole image
  int full_every = 30;  ///< a full-image detection at least every this many frames
  /// A window is the tag's bounding box grown by this fraction per side plus margin_px: more
  /// than the white border (an eighth of the black square's side) at any size, and the 12 px
  /// hold a frame's motion (under 2 px at the 0.1 mm step) and the blur's and the adaptive
  /// threshold's reach (4 px tiles). 0.25 before: 0.15 reads a fifth fewer pixels per window.
  double grow = 0.15;
  int margin_px = 12;  ///< ... plus this many pixels
};

class TagTracker {
 public:
  TagTracker(const AprilTagDetector& detector, const TrackerOptions& options)
      : detector_(detector), opt_(options) {}

  /// Detections in the contract's pixel convention, as AprilTagDetector::detect() gives them:
  /// detectInWindows(image), or detectFull(image) when that gives std::nullopt.
  std::vector<TagDetection> detect(const cv::Mat& image);

  /// The windows the next detect() reads of an image of `size`, in the order it reads them; empty
  /// when it will read the whole image (tracking off, nothing tracked, the full_every-th frame, a
  /// window under 16 px). A renderer may draw only these pixels (lib/doc/performance.md).
  std::vector<cv::Rect> nextWindows(cv::Size size) const;
  /// The windowed part of detect(), which reads only the pixels of nextWindows(image.size()):
  /// std::nullopt when the tracker needs the whole image (nextWindows was empty, or a window lost
  /// its tag); the caller then gives the whole image to detectFull(), as detect() does.
  std::optional<std::vector<TagDetection>> detectInWindows(const cv::Mat& image);
  /// Detection on the whole image; the tracker then follows what it found.
  std::vector<TagDetection> detectFull(const cv::Mat& image);
  int fullDetections() const { return full_; }
  int windowDetections() const { return windows_; }

 private:
  /// The window around a previous detection, clipped to the image (origin on multiples of 4 px).
  cv::Rect windowAround(const TagDetection& prev, cv::Size size) const;
  /// True when the next frame reads the whole image whatever the windows are.
  bool fullDue() const;
  const AprilTagDetector& detector_;
  TrackerOptions opt_;
  std::vector<TagDetection> last_;
  int since_full_ = 0;
  int full_ = 0, windows_ = 0;
};

}  // namespace nbv
