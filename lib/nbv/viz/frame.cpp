#include "nbv/viz/frame.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "nbv/viz/draw.hpp"

namespace nbv::viz {

namespace {

// Any 1/3/4-channel image as 8-bit BGR.
cv::Mat toBgr8(const cv::Mat& in) {
  if (in.empty()) return {};
  cv::Mat img8;
  if (in.depth() == CV_8U)
    img8 = in;
  else if (in.depth() == CV_16U)
    in.convertTo(img8, CV_8U, 1.0 / 257.0);
  else if (in.depth() == CV_32F || in.depth() == CV_64F)
    in.convertTo(img8, CV_8U, 255.0);  // floating-point images in [0, 1]
  else
    in.convertTo(img8, CV_8U);
  cv::Mat out;
  switch (img8.channels()) {
    case 1:
      cv::cvtColor(img8, out, cv::COLOR_GRAY2BGR);
      break;
    case 4:
      cv::cvtColor(img8, out, cv::COLOR_BGRA2BGR);
      break;
    case 3:
      out = img8.clone();
      break;
    default: {
      std::vector<cv::Mat> ch;
      cv::split(img8, ch);
      cv::cvtColor(ch[0], out, cv::COLOR_GRAY2BGR);
    }
  }
  return out;
}

cv::Mat placeholder(cv::Size size, const std::string& text) {
  cv::Mat p(size, CV_8UC3, cv::Scalar(70, 70, 70));
  const double fs = std::clamp(size.width / 900.0, 0.4, 2.0);
  const cv::Size s = textSize(text, fs, 1);
  drawText(p, text, {(size.width - s.width) / 2, (size.height + s.height) / 2}, fs,
           cv::Scalar(220, 220, 220));
  return p;
}

cv::Mat resizeToHeight(const cv::Mat& img, int height) {
  if (img.rows == height) return img;
  const int w = std::max(1, static_cast<int>(std::lround(img.cols * double(height) / img.rows)));
  cv::Mat out;
  cv::resize(img, out, cv::Size(w, height), 0, 0,
             height < img.rows ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

std::string formatX(double x) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "x=%.1f", x);
  return buf;
}

}  // namespace

namespace {

// Candidate top-left corners of a w x h label block around a tag's bounding box (tl, br):
// above, below, right, left, then the same farther out (reached by a leader line).
std::vector<cv::Point> labelCandidates(cv::Point tl, cv::Point br, int w, int h, int pad) {
  std::vector<cv::Point> out;
  for (int ring = 0; ring < 3; ++ring) {
    const int d = pad + ring * (h + pad);
    out.push_back({tl.x, tl.y - d - h});
    out.push_back({tl.x, br.y + d});
    out.push_back({br.x + d + ring * w / 2, (tl.y + br.y - h) / 2});
    out.push_back({tl.x - d - w - ring * w / 2, (tl.y + br.y - h) / 2});
  }
  return out;
}

// Greedy placement: the first candidate inside the image that meets no placed box, else the one
// overlapping them least (clamped into the image).
cv::Rect placeLabel(const std::vector<cv::Point>& candidates, cv::Size block, cv::Size image,
                    const std::vector<cv::Rect>& placed) {
  cv::Rect best;
  long best_overlap = -1;
  for (const cv::Point& c : candidates) {
    cv::Rect r(c, block);
    r.x = std::clamp(r.x, 0, std::max(0, image.width - block.width));
    r.y = std::clamp(r.y, 0, std::max(0, image.height - block.height));
    long overlap = 0;
    for (const cv::Rect& p : placed) overlap += (r & p).area();
    if (r.x != c.x || r.y != c.y) overlap += 1;  // moved: prefer a candidate that fits as is
    if (best_overlap < 0 || overlap < best_overlap) {
      best = r;
      best_overlap = overlap;
    }
    if (overlap == 0) break;
  }
  return best;
}

}  // namespace

cv::Mat annotateImage(const cv::Mat& input, const std::vector<TagAnnotation>& tags) {
  cv::Mat img = toBgr8(input);
  if (img.empty()) return img;
  const double k = std::clamp(img.cols / 1024.0, 0.35, 3.0);
  const double fs = 0.6 * k;
  const int th = std::max(1, static_cast<int>(std::lround(2 * k)));
  const int pad = std::max(2, static_cast<int>(std::lround(3 * k)));
  const cv::Scalar box_color(30, 30, 30);
  // Outlines first, then the labels, so that no outline crosses a label.
  for (const auto& t : tags) {
    const cv::Scalar color = t.accepted ? kAcceptedColor : kRejectedColor;
    std::vector<cv::Point2d> outline(t.corners.begin(), t.corners.end());
    outline.push_back(t.corners[0]);
    drawPolyline(img, outline, color, th, !t.accepted);
    drawMarker(img, t.corners[0], Marker::FilledCircle, color, 3 * th + 2);  // first corner
    drawMarker(img, t.centre, Marker::Plus, color, static_cast<int>(12 * k), th);
  }
  std::vector<cv::Rect> placed;
  for (const auto& t : tags) {
    const cv::Scalar color = t.accepted ? kAcceptedColor : kRejectedColor;
    std::vector<std::string> lines = {"id " + std::to_string(t.id) + "  " + formatX(t.x_quantized)};
    if (!t.accepted) lines.front() += "  rejected";
    if (!t.note.empty()) lines.push_back(t.note);
    int base = 0, w = 0, h = 0;
    for (const auto& l : lines) {
      const cv::Size s = textSize(l, fs, 1, &base);
      w = std::max(w, s.width);
      h = std::max(h, s.height + base);
    }
    const int line_h = h + 2 * pad;
    double top = t.corners[0].y, bottom = t.corners[0].y, left = t.corners[0].x,
           right = t.corners[0].x;
    for (const auto& c : t.corners) {
      top = std::min(top, c.y);
      bottom = std::max(bottom, c.y);
      left = std::min(left, c.x);
      right = std::max(right, c.x);
    }
    const cv::Size block(w + 2 * pad, line_h * static_cast<int>(lines.size()));
    const cv::Point tl(static_cast<int>(std::lround(std::clamp(left, -1e6, 1e6))),
                       static_cast<int>(std::floor(std::clamp(top, -1e6, 1e6))));
    const cv::Point br(static_cast<int>(std::lround(std::clamp(right, -1e6, 1e6))),
                       static_cast<int>(std::ceil(std::clamp(bottom, -1e6, 1e6))));
    const auto candidates = labelCandidates(tl, br, block.width, block.height, pad);
    const cv::Rect r = placeLabel(candidates, block, img.size(), placed);
    placed.push_back(r);
    if (r.tl() != candidates[0] && r.tl() != candidates[1]) {  // away from the tag: leader line
      const cv::Point2d box_centre(r.x + 0.5 * r.width, r.y + 0.5 * r.height);
      const cv::Point2d end(std::clamp(t.centre.x, double(r.x), double(r.x + r.width)),
                            std::clamp(t.centre.y, double(r.y), double(r.y + r.height)));
      drawSegment(img, t.centre, end == t.centre ? box_centre : end, color, 1);
    }
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const int baseline_y = r.y + static_cast<int>(i) * line_h + pad + (h - base);
      drawText(img, lines[i], {r.x + pad, baseline_y}, fs,
               i == 0 ? color : cv::Scalar(255, 255, 255), 1, &box_color, pad);
    }
  }
  return img;
}

cv::Mat composeFrame(const cv::Mat& left_in, const cv::Mat& right_in, const cv::Mat& map_in,
                     const std::string& caption, int max_width) {
  cv::Mat left = toBgr8(left_in), right = toBgr8(right_in), map = toBgr8(map_in);
  const cv::Size fallback = !left.empty()    ? left.size()
                            : !right.empty() ? right.size()
                                             : cv::Size(640, 480);
  if (left.empty()) left = placeholder(fallback, "no left image");
  if (right.empty()) right = placeholder(fallback, "no right image");
  right = resizeToHeight(right, left.rows);
  std::vector<cv::Mat> row = {left, right};
  if (!map.empty()) row.push_back(resizeToHeight(map, left.rows));
  // A thin dark separator between panels.
  std::vector<cv::Mat> parts;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i > 0) parts.push_back(cv::Mat(left.rows, 4, CV_8UC3, cv::Scalar(40, 40, 40)));
    parts.push_back(row[i]);
  }
  cv::Mat top;
  cv::hconcat(parts, top);

  const double k = std::clamp(left.rows / 768.0, 0.4, 3.0);
  double fs = 0.8 * k;
  int base = 0;
  cv::Size s = textSize(caption, fs, 2, &base);
  while (s.width > top.cols - 20 && fs > 0.3) {  // shrink a long caption to fit
    fs *= 0.9;
    s = textSize(caption, fs, 2, &base);
  }
  const int bar_h = s.height + base + static_cast<int>(std::lround(16 * k));
  cv::Mat bar(bar_h, top.cols, CV_8UC3, cv::Scalar(25, 25, 25));
  if (!caption.empty())
    drawText(bar, caption, {10, (bar_h + s.height) / 2 - base / 2}, fs, colors::kWhite, 2);
  cv::Mat out;
  cv::vconcat(top, bar, out);
  if (max_width > 0 && out.cols > max_width) {
    const int h =
        std::max(1, static_cast<int>(std::lround(out.rows * double(max_width) / out.cols)));
    cv::Mat small;
    cv::resize(out, small, cv::Size(max_width, h), 0, 0, cv::INTER_AREA);
    out = small;
  }
  return out;
}

}  // namespace nbv::viz
