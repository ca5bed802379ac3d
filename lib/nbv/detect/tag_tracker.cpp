#include "nbv/detect/tag_tracker.hpp"

#include <algorithm>
#include <cmath>
#include <set>

namespace nbv {
namespace {
/// Windows under this side (px) are not worth a detection: the whole image is read instead.
constexpr int kMinWindowSide = 16;
}  // namespace

std::vector<TagDetection> TagTracker::detectFull(const cv::Mat& image) {
  ++full_;
  since_full_ = 0;
  last_ = detector_.detect(image);
  return last_;
}

std::vector<TagDetection> TagTracker::detect(const cv::Mat& image) {
  if (std::optional<std::vector<TagDetection>> found = detectInWindows(image)) return *found;
  return detectFull(image);
}

bool TagTracker::fullDue() const {
  return !opt_.enabled || last_.empty() || since_full_ + 1 >= opt_.full_every;
}

cv::Rect TagTracker::windowAround(const TagDetection& prev, cv::Size size) const {
  double x0 = prev.corners[0].x, x1 = x0, y0 = prev.corners[0].y, y1 = y0;
  for (const cv::Point2d& c : prev.corners) {
    x0 = std::min(x0, c.x), x1 = std::max(x1, c.x);
    y0 = std::min(y0, c.y), y1 = std::max(y1, c.y);
  }
  const double gx = opt_.grow * (x1 - x0) + opt_.margin_px;
  const double gy = opt_.grow * (y1 - y0) + opt_.margin_px;
  // Window origins on multiples of 4 px, so the detector's threshold tiles fall where they fall
  // on the whole image.
  const int left = static_cast<int>(std::floor((x0 - gx) / 4.0)) * 4;
  const int top = static_cast<int>(std::floor((y0 - gy) / 4.0)) * 4;
  return cv::Rect(left, top, static_cast<int>(std::ceil(x1 + gx)) - left,
                  static_cast<int>(std::ceil(y1 + gy)) - top) &
         cv::Rect(cv::Point(0, 0), size);
}

std::vector<cv::Rect> TagTracker::nextWindows(cv::Size size) const {
  if (fullDue()) return {};
  std::vector<cv::Rect> out;
  for (const TagDetection& prev : last_) {
    const cv::Rect window = windowAround(prev, size);
    if (window.width < kMinWindowSide || window.height < kMinWindowSide ||
        !checkDetectableSize(window.width, window.height, detector_.options().decimate))
      return {};
    out.push_back(window);
  }
  return out;
}

std::optional<std::vector<TagDetection>> TagTracker::detectInWindows(const cv::Mat& image) {
  // The same test as fullDue(), counting this frame.
  if (!opt_.enabled || last_.empty() || ++since_full_ >= opt_.full_every) return std::nullopt;
  std::vector<TagDetection> out;
  for (const TagDetection& prev : last_) {
    const cv::Rect window = windowAround(prev, image.size());
    if (window.width < kMinWindowSide || window.height < kMinWindowSide ||
        !checkDetectableSize(window.width, window.height, detector_.options().decimate))
      return std::nullopt;
    ++windows_;
    const cv::Point2d offset(window.x, window.y);
    bool found = false;
    for (TagDetection d : detector_.detect(image(window))) {
      d.centre += offset;
      for (cv::Point2d& c : d.corners) c += offset;
      // Overlapping windows see the same tag twice: keep it once.
      const bool seen = std::any_of(out.begin(), out.end(), [&](const TagDetection& o) {
        return o.id == d.id && cv::norm(o.centre - d.centre) < 1.0;
      });
      if (d.id == prev.id) found = true;
      if (!seen) out.push_back(d);
    }
    if (!found) return std::nullopt;  // lost it: look everywhere
  }
  std::sort(out.begin(), out.end(),
            [](const TagDetection& a, const TagDetection& b) { return a.id < b.id; });
  last_ = out;
  return out;
}

}  // namespace nbv
