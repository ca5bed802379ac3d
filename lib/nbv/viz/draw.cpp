#include "nbv/viz/draw.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

namespace nbv::viz {

namespace colors {
cv::Scalar palette(std::size_t i) {
  // Tableau-like qualitative palette, BGR.
  static const cv::Scalar kColors[] = {
      {180, 119, 31}, {14, 127, 255},  {44, 160, 44},   {40, 39, 214},  {189, 103, 148},
      {75, 86, 140},  {194, 119, 227}, {127, 127, 127}, {34, 189, 188}, {207, 190, 23}};
  return kColors[i % (sizeof(kColors) / sizeof(kColors[0]))];
}
}  // namespace colors

namespace {

constexpr int kShift = 4;  // sub-pixel bits of cv::line / cv::circle / cv::fillPoly
constexpr double kOne = 1 << kShift;

cv::Point fixedPoint(cv::Point2d p) {
  return {static_cast<int>(std::lround(p.x * kOne)), static_cast<int>(std::lround(p.y * kOne))};
}

bool finite(cv::Point2d p) {
  return std::isfinite(p.x) && std::isfinite(p.y);
}

// Liang-Barsky clipping of segment a-b to [x0, x1] x [y0, y1]. False when nothing is left.
bool clipSegment(cv::Point2d& a, cv::Point2d& b, double x0, double y0, double x1, double y1) {
  const double dx = b.x - a.x, dy = b.y - a.y;
  double t0 = 0.0, t1 = 1.0;
  const double p[4] = {-dx, dx, -dy, dy};
  const double q[4] = {a.x - x0, x1 - a.x, a.y - y0, y1 - a.y};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      if (t > t1) return false;
      t0 = std::max(t0, t);
    } else {
      if (t < t0) return false;
      t1 = std::min(t1, t);
    }
  }
  const cv::Point2d a0 = a;
  a = a0 + t0 * cv::Point2d(dx, dy);
  b = a0 + t1 * cv::Point2d(dx, dy);
  return true;
}

}  // namespace

void drawSegment(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& color,
                 int thickness) {
  if (!finite(a) || !finite(b)) return;
  const double m = thickness + 2.0;
  if (!clipSegment(a, b, -m, -m, img.cols - 1 + m, img.rows - 1 + m)) return;
  cv::line(img, fixedPoint(a), fixedPoint(b), color, thickness, cv::LINE_AA, kShift);
}

void drawPolyline(cv::Mat& img, const std::vector<cv::Point2d>& pts, const cv::Scalar& color,
                  int thickness, bool dashed) {
  const double dash = 4.0 * thickness + 6.0, gap = 2.0 * thickness + 4.0;
  double phase = 0.0;  // distance travelled within the current dash + gap period
  for (std::size_t i = 1; i < pts.size(); ++i) {
    const cv::Point2d a = pts[i - 1], b = pts[i];
    if (!finite(a) || !finite(b)) {
      phase = 0.0;
      continue;
    }
    if (!dashed) {
      drawSegment(img, a, b, color, thickness);
      continue;
    }
    const cv::Point2d d = b - a;
    const double len = std::hypot(d.x, d.y);
    if (len <= 0.0) continue;
    if (len > 1e5) {  // far outside any image: do not walk millions of dashes
      drawSegment(img, a, b, color, thickness);
      continue;
    }
    const cv::Point2d dir = d / len;
    double s = 0.0;
    while (s < len) {
      const bool on = phase < dash;
      const double run = std::min(len - s, on ? dash - phase : dash + gap - phase);
      if (on) drawSegment(img, a + s * dir, a + (s + run) * dir, color, thickness);
      s += run;
      phase += run;
      if (phase >= dash + gap - 1e-12) phase = 0.0;
    }
  }
}

void drawMarker(cv::Mat& img, cv::Point2d c, Marker marker, const cv::Scalar& color, int size_px,
                int thickness) {
  if (!finite(c)) return;
  const double h = 0.5 * size_px;
  auto poly = [&](std::vector<cv::Point2d> corners, bool filled) {
    if (filled) {
      std::vector<cv::Point> fixed;
      for (const auto& p : corners) fixed.push_back(fixedPoint(p));
      cv::fillPoly(img, std::vector<std::vector<cv::Point>>{fixed}, color, cv::LINE_AA, kShift);
    } else {
      corners.push_back(corners.front());
      drawPolyline(img, corners, color, thickness, false);
    }
  };
  switch (marker) {
    case Marker::Cross:
      drawSegment(img, c + cv::Point2d(-h, -h), c + cv::Point2d(h, h), color, thickness);
      drawSegment(img, c + cv::Point2d(-h, h), c + cv::Point2d(h, -h), color, thickness);
      break;
    case Marker::Plus:
      drawSegment(img, c + cv::Point2d(-h, 0), c + cv::Point2d(h, 0), color, thickness);
      drawSegment(img, c + cv::Point2d(0, -h), c + cv::Point2d(0, h), color, thickness);
      break;
    case Marker::Circle:
    case Marker::FilledCircle:
      cv::circle(img, fixedPoint(c), static_cast<int>(std::lround(h * kOne)), color,
                 marker == Marker::FilledCircle ? cv::FILLED : thickness, cv::LINE_AA, kShift);
      break;
    case Marker::Triangle:
    case Marker::FilledTriangle: {
      // Equilateral, pointing up, centred on its centroid.
      const double r = h * 1.15;
      poly({c + cv::Point2d(0, -r), c + cv::Point2d(0.866 * r, 0.5 * r),
            c + cv::Point2d(-0.866 * r, 0.5 * r)},
           marker == Marker::FilledTriangle);
      break;
    }
    case Marker::Square:
      poly({c + cv::Point2d(-h, -h), c + cv::Point2d(h, -h), c + cv::Point2d(h, h),
            c + cv::Point2d(-h, h)},
           false);
      break;
    case Marker::Diamond:
      poly({c + cv::Point2d(0, -h), c + cv::Point2d(h, 0), c + cv::Point2d(0, h),
            c + cv::Point2d(-h, 0)},
           false);
      break;
  }
}

cv::Size textSize(const std::string& text, double scale, int thickness, int* baseline) {
  int base = 0;
  const cv::Size s = cv::getTextSize(text, kFont, scale, thickness, &base);
  if (baseline) *baseline = base;
  return s;
}

namespace {
thread_local TextLayout* active_layout = nullptr;
thread_local int group_depth = 0;
}  // namespace

TextLayout::TextLayout() : previous_(active_layout) {
  active_layout = this;
}
TextLayout::~TextLayout() {
  active_layout = previous_;
}

std::vector<TextBox> TextLayout::on(const cv::Mat& img) const {
  std::vector<TextBox> out;
  for (const TextBox& b : boxes_)
    if (b.image == img.datastart) out.push_back(b);
  return out;
}

TextGroup::TextGroup() {
  ++group_depth;
}
TextGroup::~TextGroup() {
  --group_depth;
}

void recordText(const cv::Mat& img, const cv::Rect& rect, const std::string& text,
                bool background) {
  if (!active_layout || img.empty()) return;
  cv::Size whole;
  cv::Point ofs;
  img.locateROI(whole, ofs);
  active_layout->boxes().push_back({text, rect + ofs, img.datastart, whole, background, {}});
}

void coverText(const cv::Mat& img, const cv::Rect& rect) {
  if (!active_layout || img.empty()) return;
  cv::Size whole;
  cv::Point ofs;
  img.locateROI(whole, ofs);
  const cv::Rect r = rect + ofs;
  auto& boxes = active_layout->boxes();
  boxes.erase(std::remove_if(boxes.begin(), boxes.end(),
                             [&](const TextBox& b) {
                               return b.background && b.image == img.datastart &&
                                      (b.rect & r).area() > 0;
                             }),
              boxes.end());
}

void relocateText(const cv::Mat& from, const cv::Mat& to, cv::Point offset) {
  if (!active_layout || from.empty() || to.empty()) return;
  cv::Size whole;
  cv::Point ofs;
  to.locateROI(whole, ofs);
  for (TextBox& b : active_layout->boxes())
    if (b.image == from.datastart) {
      b.image = to.datastart;
      b.image_size = whole;
      b.rect += offset + ofs;
    }
}

void nameText(const cv::Mat& img, const std::string& name) {
  if (!active_layout || img.empty()) return;
  for (TextBox& b : active_layout->boxes())
    if (b.image == img.datastart) {
      b.image = nullptr;
      b.file = name;
    }
}

cv::Rect textRect(const std::string& text, cv::Point org, double scale, int thickness, int pad_px) {
  int base = 0;
  const cv::Size s = textSize(text, scale, thickness, &base);
  return {org.x - pad_px, org.y - s.height - pad_px, s.width + 2 * pad_px,
          s.height + base + 2 * pad_px};
}

void drawText(cv::Mat& img, const std::string& text, cv::Point org, double scale,
              const cv::Scalar& color, int thickness, const cv::Scalar* box, int pad_px) {
  if (group_depth == 0)
    recordText(img, textRect(text, org, scale, thickness, box ? pad_px : 0), text);
  if (box) {
    int base = 0;
    const cv::Size s = textSize(text, scale, thickness, &base);
    cv::rectangle(img, cv::Point(org.x - pad_px, org.y - s.height - pad_px),
                  cv::Point(org.x + s.width + pad_px, org.y + base + pad_px), *box, cv::FILLED);
  }
  cv::putText(img, text, org, kFont, scale, color, thickness, cv::LINE_AA);
}

// 1-2-5 steps: step = m 10^e with m in {1, 2, 5}, the smallest such that span / step <= target.
double niceStep(double span, int target_ticks) {
  if (!(span > 0.0) || !std::isfinite(span)) return 1.0;
  const double raw = span / std::max(1, target_ticks);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double n = raw / mag;
  const double eps = 1e-9;
  const double m = n <= 1.0 + eps ? 1.0 : n <= 2.0 + eps ? 2.0 : n <= 5.0 + eps ? 5.0 : 10.0;
  return m * mag;
}

std::vector<double> ticksIn(double lo, double hi, double step) {
  std::vector<double> ticks;
  if (!(step > 0.0) || !std::isfinite(lo) || !std::isfinite(hi) || hi < lo) return ticks;
  const double tol = step * 1e-9;
  const double first = std::ceil((lo - tol) / step);
  const double last = std::floor((hi + tol) / step);
  if (last - first > 1000.0) return ticks;  // a step this small is a caller error; draw nothing
  for (double k = first; k <= last; k += 1.0) ticks.push_back(k * step);
  return ticks;
}

std::string formatTick(double value, double step) {
  char buf[64];
  if (std::abs(value) < std::abs(step) * 1e-9) return "0";
  const int e = static_cast<int>(std::floor(std::log10(std::abs(step)) + 1e-9));
  if (e < -8 || e > 7) {
    std::snprintf(buf, sizeof(buf), "%.3g", value);
  } else {
    std::snprintf(buf, sizeof(buf), "%.*f", std::max(0, -e), value);
  }
  return buf;
}

std::string formatLength(double metres) {
  char buf[64];
  const double a = std::abs(metres);
  if (a >= 1.0 || a == 0.0)
    std::snprintf(buf, sizeof(buf), "%.3g m", metres);
  else if (a >= 0.01)
    std::snprintf(buf, sizeof(buf), "%.3g cm", metres * 100.0);
  else if (a >= 1e-4)
    std::snprintf(buf, sizeof(buf), "%.3g mm", metres * 1e3);
  else
    std::snprintf(buf, sizeof(buf), "%.3g um", metres * 1e6);
  return buf;
}

}  // namespace nbv::viz
