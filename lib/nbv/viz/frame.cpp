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

cv::Mat annotateImage(const cv::Mat& input, const std::vector<TagAnnotation>& tags) {
  cv::Mat img = toBgr8(input);
  if (img.empty()) return img;
  const double k = std::clamp(img.cols / 1024.0, 0.35, 3.0);
  const double fs = 0.6 * k;
  const int th = std::max(1, static_cast<int>(std::lround(2 * k)));
  const int pad = std::max(2, static_cast<int>(std::lround(3 * k)));
  const cv::Scalar box_color(30, 30, 30);
  for (const auto& t : tags) {
    const cv::Scalar color = t.accepted ? kAcceptedColor : kRejectedColor;
    std::vector<cv::Point2d> outline(t.corners.begin(), t.corners.end());
    outline.push_back(t.corners[0]);
    drawPolyline(img, outline, color, th, !t.accepted);
    drawMarker(img, t.corners[0], Marker::FilledCircle, color, 3 * th + 2);  // first corner
    drawMarker(img, t.centre, Marker::Plus, color, static_cast<int>(12 * k), th);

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
    double top = t.corners[0].y, bottom = t.corners[0].y, left = t.corners[0].x;
    for (const auto& c : t.corners) {
      top = std::min(top, c.y);
      bottom = std::max(bottom, c.y);
      left = std::min(left, c.x);
    }
    const int block_h = line_h * static_cast<int>(lines.size());
    int y0 = static_cast<int>(std::floor(top)) - pad - block_h;  // above the tag
    if (y0 < 0) y0 = static_cast<int>(std::ceil(bottom)) + pad;  // else below it
    y0 = std::clamp(y0, 0, std::max(0, img.rows - block_h));
    const int x0 =
        std::clamp(static_cast<int>(std::lround(left)), pad, std::max(pad, img.cols - w - pad));
    for (std::size_t i = 0; i < lines.size(); ++i) {
      const int baseline_y = y0 + static_cast<int>(i) * line_h + pad + (h - base);
      drawText(img, lines[i], {x0, baseline_y}, fs, i == 0 ? color : cv::Scalar(255, 255, 255), 1,
               &box_color, pad);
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
