#include "nbv/viz/map.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

namespace nbv::viz {

namespace {

constexpr int kShift = 4;

cv::Point fixedPoint(cv::Point2d p) {
  return {static_cast<int>(std::lround(p.x * (1 << kShift))),
          static_cast<int>(std::lround(p.y * (1 << kShift)))};
}

// Sutherland-Hodgman clipping of a polygon to the rectangle [x0, x1] x [y0, y1].
std::vector<cv::Point2d> clipPolygon(std::vector<cv::Point2d> poly, double x0, double y0, double x1,
                                     double y1) {
  auto clipEdge = [&](const std::vector<cv::Point2d>& in, auto inside, auto cross) {
    std::vector<cv::Point2d> out;
    for (std::size_t i = 0; i < in.size(); ++i) {
      const cv::Point2d a = in[i], b = in[(i + 1) % in.size()];
      const bool ia = inside(a), ib = inside(b);
      if (ia) out.push_back(a);
      if (ia != ib) out.push_back(cross(a, b));
    }
    return out;
  };
  auto atX = [](double x) {
    return [x](cv::Point2d a, cv::Point2d b) {
      const double t = (x - a.x) / (b.x - a.x);
      return cv::Point2d(x, a.y + t * (b.y - a.y));
    };
  };
  auto atY = [](double y) {
    return [y](cv::Point2d a, cv::Point2d b) {
      const double t = (y - a.y) / (b.y - a.y);
      return cv::Point2d(a.x + t * (b.x - a.x), y);
    };
  };
  poly = clipEdge(
      poly, [x0](cv::Point2d p) { return p.x >= x0; }, atX(x0));
  poly = clipEdge(
      poly, [x1](cv::Point2d p) { return p.x <= x1; }, atX(x1));
  poly = clipEdge(
      poly, [y0](cv::Point2d p) { return p.y >= y0; }, atY(y0));
  poly = clipEdge(
      poly, [y1](cv::Point2d p) { return p.y <= y1; }, atY(y1));
  return poly;
}

}  // namespace

void Bounds::include(const Vec2& p) {
  x_min = std::min(x_min, p.x());
  x_max = std::max(x_max, p.x());
  y_min = std::min(y_min, p.y());
  y_max = std::max(y_max, p.y());
}

Bounds Bounds::expanded(double m) const {
  return {x_min - m, x_max + m, y_min - m, y_max + m};
}

Bounds Bounds::padded(double fraction) const {
  return expanded(fraction * std::max(width(), height()));
}

Bounds boundsOf(const std::vector<Vec2>& points, double margin_m) {
  const double inf = std::numeric_limits<double>::infinity();
  Bounds b{inf, -inf, inf, -inf};
  for (const auto& p : points)
    if (std::isfinite(p.x()) && std::isfinite(p.y())) b.include(p);
  if (!(b.x_min <= b.x_max)) return Bounds{};
  b = b.expanded(margin_m);
  if (!(b.width() > 0.0) && !(b.height() > 0.0)) b = b.expanded(0.5);
  return b;
}

Bounds boundsOf(const std::vector<Pose2>& poses, double margin_m) {
  std::vector<Vec2> pts;
  pts.reserve(poses.size());
  for (const auto& p : poses) pts.push_back(p.r);
  return boundsOf(pts, margin_m);
}

// The n-sigma ellipse (x - m)^T U^-1 (x - m) = n^2 has the axis-aligned half-widths n sqrt(U_xx)
// and n sqrt(U_yy).
Bounds ellipseBounds(const Vec2& mean, const Mat2& cov, double n_sigma) {
  const double hx = n_sigma * std::sqrt(std::max(0.0, cov(0, 0)));
  const double hy = n_sigma * std::sqrt(std::max(0.0, cov(1, 1)));
  return {mean.x() - hx, mean.x() + hx, mean.y() - hy, mean.y() + hy};
}

TopDownMap::TopDownMap(const Bounds& requested, int width_px, int height_px) {
  const int w = std::max(16, width_px), h = std::max(16, height_px);
  image_ = cv::Mat(h, w, CV_8UC3, colors::kWhite);
  Bounds b = requested;
  if (!std::isfinite(b.x_min) || !std::isfinite(b.x_max) || !std::isfinite(b.y_min) ||
      !std::isfinite(b.y_max))
    b = Bounds{};
  if (b.x_max < b.x_min) std::swap(b.x_min, b.x_max);
  if (b.y_max < b.y_min) std::swap(b.y_min, b.y_max);
  const double bw = std::max(b.width(), 1e-9), bh = std::max(b.height(), 1e-9);
  // Equal aspect: one scale for both axes, the larger extent (relative to the image) fits.
  ppm_ = std::min((w - 1) / bw, (h - 1) / bh);
  const double sw = (w - 1) / ppm_, sh = (h - 1) / ppm_;
  const Vec2 c = b.centre();
  bounds_ = {c.x() - 0.5 * sw, c.x() + 0.5 * sw, c.y() - 0.5 * sh, c.y() + 0.5 * sh};
}

cv::Point2d TopDownMap::toPixel(const Vec2& p) const {
  return {(p.x() - bounds_.x_min) * ppm_, (bounds_.y_max - p.y()) * ppm_};
}

Vec2 TopDownMap::toWorld(const cv::Point2d& px) const {
  return {bounds_.x_min + px.x / ppm_, bounds_.y_max - px.y / ppm_};
}

double TopDownMap::fontScale() const {
  return std::clamp(0.5 * std::min(image_.cols, image_.rows) / 700.0, 0.35, 1.2);
}

void TopDownMap::drawGrid() {
  const double fs = fontScale();
  const int target = std::max(2, std::min(image_.cols, image_.rows) / 90);
  const double step = niceStep(std::min(bounds_.width(), bounds_.height()), target);
  const cv::Scalar label_color(90, 90, 90);
  int base = 0;
  const int th = textSize("0", fs, 1, &base).height;
  const double W = image_.cols - 1, H = image_.rows - 1;
  const double top = top_reserved_;  // lines stay off a title drawn before
  for (double x : ticksIn(bounds_.x_min, bounds_.x_max, step)) {
    const double u = toPixel({x, 0}).x;
    drawSegment(image_, {u, top}, {u, H}, colors::kLightGray, 1);
  }
  for (double y : ticksIn(bounds_.y_min, bounds_.y_max, step)) {
    const double v = toPixel({0, y}).y;
    if (v >= top) drawSegment(image_, {0, v}, {W, v}, colors::kLightGray, 1);
  }
  // Labels after the lines so no line crosses a label; the origin axes slightly darker.
  if (bounds_.x_min <= 0 && bounds_.x_max >= 0) {
    const double u = toPixel({0, 0}).x;
    drawSegment(image_, {u, top}, {u, H}, colors::kGray, 1);
  }
  if (bounds_.y_min <= 0 && bounds_.y_max >= 0 && toPixel({0, 0}).y >= top) {
    const double v = toPixel({0, 0}).y;
    drawSegment(image_, {0, v}, {W, v}, colors::kGray, 1);
  }
  // Axis names with the unit: "x [m]" at the right end of the bottom edge, "y [m]" at the top of
  // the left edge; the tick labels leave room for them.
  const TextGroup grid_labels;  // recorded as background labels below
  const auto label = [&](const std::string& s, cv::Point org) {
    drawText(image_, s, org, fs, label_color);
    recordText(image_, textRect(s, org, fs, 1, 0), s, true);
  };
  const std::string x_name = "x [m]", y_name = "y [m]";
  const int x_name_left = image_.cols - 4 - textSize(x_name, fs, 1).width;
  label(x_name, {x_name_left, image_.rows - 2 - base});
  int last_right = -1000;
  for (double x : ticksIn(bounds_.x_min, bounds_.x_max, step)) {
    const double u = toPixel({x, 0}).x;
    const std::string s = formatTick(x, step);
    const int w = textSize(s, fs, 1).width;
    const int left = static_cast<int>(std::lround(u)) + 3;
    if (left < last_right + 8 || left + w > x_name_left - 8) continue;
    label(s, {left, image_.rows - 2 - base});
    last_right = left + w;
  }
  const int y_name_v = top_reserved_ + 6 + th;
  label(y_name, {3, y_name_v});
  for (double y : ticksIn(bounds_.y_min, bounds_.y_max, step)) {
    const int v = static_cast<int>(std::lround(toPixel({0, y}).y));
    // Not under the title or the axis name, nor in the bottom-left corner kept for the scale bar.
    if (v - 3 - th < y_name_v + base + 4 || v > image_.rows - 5 * th - 30) continue;
    label(formatTick(y, step), {3, v - 3});
  }
}

void TopDownMap::drawTrueTarget(const Vec2& p, const cv::Scalar& color, int size_px) {
  drawMarker(image_, toPixel(p), Marker::Cross, color, size_px, 2);
}

void TopDownMap::drawEstimate(const Vec2& mean, const Mat2& cov, double n_sigma,
                              const cv::Scalar& color, Marker marker, int marker_px,
                              int thickness) {
  const Mat2 sym = 0.5 * (cov + cov.transpose());
  if (sym.allFinite() && mean.allFinite()) {
    Eigen::SelfAdjointEigenSolver<Mat2> es(sym);
    const Vec2 l = es.eigenvalues().cwiseMax(0.0);
    const Mat2 V = es.eigenvectors();
    const Vec2 a1 = n_sigma * std::sqrt(l(0)) * V.col(0);
    const Vec2 a2 = n_sigma * std::sqrt(l(1)) * V.col(1);
    constexpr int kN = 96;
    std::vector<cv::Point2d> pts;
    pts.reserve(kN + 1);
    for (int i = 0; i <= kN; ++i) {
      const double t = 2.0 * kPi * (i % kN) / kN;
      pts.push_back(toPixel(mean + std::cos(t) * a1 + std::sin(t) * a2));
    }
    drawPolyline(image_, pts, color, thickness, false);
  }
  if (marker_px > 0) drawMarker(image_, toPixel(mean), marker, color, marker_px, thickness);
}

void TopDownMap::drawEstimates(const std::map<int, TargetEstimate>& estimates, double n_sigma,
                               const cv::Scalar& color, bool label_ids) {
  for (const auto& [id, e] : estimates) {
    drawEstimate(e.mean, e.cov, n_sigma, color);
    if (label_ids) drawLabel(e.mean, std::to_string(id), color);
  }
}

void TopDownMap::drawCamera(const Pose2& pose, const StereoRig& rig, double fov_length_m,
                            const cv::Scalar& color) {
  const double c = rig.fovApexDepth(), alpha = rig.alpha(), L = std::max(0.0, fov_length_m);
  const cv::Point2d apex = toPixel(pose.toGlobal({0.0, c}));
  const cv::Point2d left = toPixel(pose.toGlobal({-alpha * L, c + L}));
  const cv::Point2d right = toPixel(pose.toGlobal({alpha * L, c + L}));
  // Light fill of the wedge (12 % opacity), clipped to the image first.
  const auto poly =
      clipPolygon({apex, left, right}, -2.0, -2.0, image_.cols + 1.0, image_.rows + 1.0);
  if (poly.size() >= 3) {
    double x0 = poly[0].x, x1 = x0, y0 = poly[0].y, y1 = y0;
    for (const auto& p : poly) {
      x0 = std::min(x0, p.x);
      x1 = std::max(x1, p.x);
      y0 = std::min(y0, p.y);
      y1 = std::max(y1, p.y);
    }
    const int ix = static_cast<int>(std::floor(x0)), iy = static_cast<int>(std::floor(y0));
    const cv::Rect roi = cv::Rect(ix, iy, static_cast<int>(std::ceil(x1)) - ix + 2,
                                  static_cast<int>(std::ceil(y1)) - iy + 2) &
                         cv::Rect(0, 0, image_.cols, image_.rows);
    if (roi.area() > 0) {
      cv::Mat view = image_(roi);
      cv::Mat overlay = view.clone();
      std::vector<cv::Point> fixed;
      for (const auto& p : poly) fixed.push_back(fixedPoint(p - cv::Point2d(roi.x, roi.y)));
      cv::fillPoly(overlay, std::vector<std::vector<cv::Point>>{fixed}, color, cv::LINE_AA, kShift);
      cv::addWeighted(overlay, 0.12, view, 0.88, 0.0, view);
    }
  }
  drawSegment(image_, apex, left, color, 1);
  drawSegment(image_, apex, right, color, 1);
  // Body: the baseline between the two optical centres, a dot and a heading tick.
  const cv::Point2d body = toPixel(pose.r);
  drawSegment(image_, toPixel(pose.toGlobal({eyeOffset(rig, Eye::Left), 0.0})),
              toPixel(pose.toGlobal({eyeOffset(rig, Eye::Right), 0.0})), color, 3);
  const double tick = 16.0 * std::max(1.0, fontScale() / 0.5);
  drawSegment(image_, body, body + tick * cv::Point2d(std::cos(pose.theta), -std::sin(pose.theta)),
              color, 2);
  drawMarker(image_, body, Marker::FilledCircle, color, 7);
}

void TopDownMap::drawPath(const std::vector<Pose2>& poses, const cv::Scalar& color, bool dashed,
                          int thickness) {
  std::vector<cv::Point2d> pts;
  pts.reserve(poses.size());
  for (const auto& p : poses) pts.push_back(toPixel(p.r));
  drawPolyline(image_, pts, color, thickness, dashed);
}

void TopDownMap::drawPath(const std::vector<Vec2>& points, const cv::Scalar& color, bool dashed,
                          int thickness) {
  std::vector<cv::Point2d> pts;
  pts.reserve(points.size());
  for (const auto& p : points) pts.push_back(toPixel(p));
  drawPolyline(image_, pts, color, thickness, dashed);
}

void TopDownMap::drawPolygon(const std::vector<Vec2>& vertices, const cv::Scalar& color,
                             bool dashed, int thickness) {
  if (vertices.empty()) return;
  std::vector<cv::Point2d> pts;
  pts.reserve(vertices.size() + 1);
  for (const auto& p : vertices) pts.push_back(toPixel(p));
  pts.push_back(pts.front());
  drawPolyline(image_, pts, color, thickness, dashed);
}

void TopDownMap::drawPoint(const Vec2& p, const cv::Scalar& color, Marker marker, int size_px,
                           int thickness) {
  drawMarker(image_, toPixel(p), marker, color, size_px, thickness);
}

void TopDownMap::drawBounds(const Bounds& b, const cv::Scalar& color, bool dashed, int thickness) {
  drawPolyline(
      image_,
      {toPixel({b.x_min, b.y_min}), toPixel({b.x_max, b.y_min}), toPixel({b.x_max, b.y_max}),
       toPixel({b.x_min, b.y_max}), toPixel({b.x_min, b.y_min})},
      color, thickness, dashed);
}

void TopDownMap::drawLabel(const Vec2& p, const std::string& text, const cv::Scalar& color, int dx,
                           int dy) {
  const cv::Point2d px = toPixel(p);
  if (!std::isfinite(px.x) || !std::isfinite(px.y) || std::abs(px.x) > 1e6 || std::abs(px.y) > 1e6)
    return;
  drawText(image_, text,
           {static_cast<int>(std::lround(px.x)) + dx, static_cast<int>(std::lround(px.y)) + dy},
           fontScale(), color);
}

void TopDownMap::drawTitle(const std::string& title) {
  const double fs = 1.3 * fontScale();
  int base = 0;
  const cv::Size s = textSize(title, fs, 2, &base);
  const cv::Point org((image_.cols - s.width) / 2, s.height + 8);
  coverText(image_, textRect(title, org, fs, 2, 3));
  drawText(image_, title, org, fs, colors::kBlack, 2, &colors::kWhite);
  top_reserved_ = std::max(top_reserved_, s.height + base + 12);
}

TopDownMap::LegendLayout TopDownMap::legendLayout(const std::vector<LegendEntry>& entries,
                                                  Corner corner) const {
  LegendLayout l;
  l.fs = fontScale();
  l.pad = std::max(4, static_cast<int>(std::lround(8 * l.fs / 0.5)));
  l.sample = static_cast<int>(std::lround(44 * l.fs / 0.5));
  int text_w = 0, base = 0;
  for (const auto& e : entries) {
    const cv::Size s = textSize(e.label, l.fs, 1, &base);
    text_w = std::max(text_w, s.width);
    l.line_h = std::max(l.line_h, s.height + base);
  }
  l.line_h = std::max(l.line_h, 12) + l.pad;
  const int bw = 3 * l.pad + l.sample + text_w,
            bh = l.pad + l.line_h * static_cast<int>(entries.size());
  const int m = 10;
  const bool right = corner == Corner::TopRight || corner == Corner::BottomRight;
  const bool bottom = corner == Corner::BottomLeft || corner == Corner::BottomRight;
  // Top legends go below the title; bottom ones leave the lowest rows to the grid labels and the
  // scale bar.
  l.box = cv::Rect(right ? image_.cols - bw - m : m,
                   bottom ? image_.rows - bh - m - 2 * l.line_h : m + top_reserved_, bw, bh);
  return l;
}

Corner TopDownMap::emptiestCorner(const std::vector<LegendEntry>& entries) const {
  // Ink = pixels darker than the grid lines, counted under each candidate box.
  cv::Mat gray, ink;
  cv::cvtColor(image_, gray, cv::COLOR_BGR2GRAY);
  cv::threshold(gray, ink, 200, 255, cv::THRESH_BINARY_INV);
  Corner best = Corner::TopRight;
  int best_hits = -1;
  for (Corner c : {Corner::TopRight, Corner::TopLeft, Corner::BottomRight, Corner::BottomLeft}) {
    const cv::Rect r = legendLayout(entries, c).box & cv::Rect(0, 0, image_.cols, image_.rows);
    const int hits = r.area() > 0 ? cv::countNonZero(ink(r)) : 0;
    if (best_hits < 0 || hits < best_hits) {
      best_hits = hits;
      best = c;
    }
  }
  return best;
}

void TopDownMap::drawLegend(const std::vector<LegendEntry>& entries, Corner corner) {
  if (entries.empty()) return;
  const LegendLayout l = legendLayout(entries, corner);
  const cv::Rect& box = l.box;
  const double fs = l.fs;
  const int pad = l.pad, sample = l.sample, line_h = l.line_h;
  int base = 0;
  cv::rectangle(image_, box, colors::kWhite, cv::FILLED);
  cv::rectangle(image_, box, colors::kGray, 1);
  coverText(image_, box);
  recordText(image_, box, "legend");
  const TextGroup rows;  // the box above stands for its rows
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const auto& e = entries[i];
    const double y = box.y + pad + static_cast<double>(i) * line_h + (line_h - pad) / 2.0;
    const double x0 = box.x + pad;
    if (e.is_line)
      drawPolyline(image_, {{x0, y}, {x0 + sample, y}}, e.color, e.thickness, e.dashed);
    else
      drawMarker(image_, {x0 + sample / 2.0, y}, e.marker, e.color, std::min(line_h - pad, 14),
                 e.thickness);
    const cv::Size s = textSize(e.label, fs, 1, &base);
    drawText(image_, e.label, {box.x + 2 * pad + sample, static_cast<int>(y) + s.height / 2}, fs,
             colors::kBlack);
  }
}

int TopDownMap::scaleBarTop() const {
  const cv::Size s = textSize(formatLength(niceStep(bounds_.width() / 5.0, 1)), fontScale(), 1);
  return image_.rows - 16 - 3 * s.height - 14;
}

void TopDownMap::drawScaleBar() {
  const double fs = fontScale();
  const double len_m = niceStep(bounds_.width() / 5.0, 1);
  const double len_px = len_m * ppm_;
  int base = 0;
  const std::string label = formatLength(len_m);
  const cv::Size s = textSize(label, fs, 1, &base);
  const double x0 = 16, y = image_.rows - 16.0 - 2.0 * s.height;  // box top: scaleBarTop()
  const cv::Rect box(static_cast<int>(x0) - 6, static_cast<int>(y) - s.height - 14,
                     static_cast<int>(std::max(len_px, double(s.width))) + 12, s.height + 24);
  cv::rectangle(image_, box, colors::kWhite, cv::FILLED);
  coverText(image_, box);
  drawSegment(image_, {x0, y}, {x0 + len_px, y}, colors::kBlack, 2);
  drawSegment(image_, {x0, y - 5}, {x0, y + 5}, colors::kBlack, 2);
  drawSegment(image_, {x0 + len_px, y - 5}, {x0 + len_px, y + 5}, colors::kBlack, 2);
  drawText(image_, label,
           {static_cast<int>(x0 + 0.5 * len_px) - s.width / 2, static_cast<int>(y) - 8}, fs,
           colors::kBlack);
}

void TopDownMap::drawNorthArrow() {
  const double fs = fontScale();
  const double len = 30.0 * std::max(1.0, fs / 0.5);
  const cv::Point2d tip(image_.cols - 24.0, image_.rows - 40.0 - 20.0 * fs / 0.5 - len);
  const cv::Point2d tail = tip + cv::Point2d(0, len);
  drawSegment(image_, tail, tip, colors::kBlack, 2);
  drawSegment(image_, tip, tip + cv::Point2d(-6, 10), colors::kBlack, 2);
  drawSegment(image_, tip, tip + cv::Point2d(6, 10), colors::kBlack, 2);
  const cv::Size s = textSize("N", fs, 1);
  drawText(image_, "N", {static_cast<int>(tip.x) - s.width / 2, static_cast<int>(tip.y) - 6}, fs,
           colors::kBlack);
}

void drawZoomInsets(TopDownMap& map, const std::vector<TargetInset>& targets, double n_sigma,
                    const cv::Scalar& set_color, const cv::Scalar& ellipse_color, int inset_px,
                    double min_span_px) {
  cv::Mat& img = map.image();
  inset_px = std::max(48, std::min(inset_px, std::min(img.cols, img.rows) / 2));
  const int gap = 8;
  int x = gap;
  const int y = map.scaleBarTop() - inset_px - gap;  // above the scale bar
  if (y < 0) return;
  for (const TargetInset& t : targets) {
    Bounds b = ellipseBounds(t.mean, t.cov, n_sigma);
    for (const Vec2& v : t.set) b.include(v);
    if (t.truth) b.include(*t.truth);
    if (std::max(b.width(), b.height()) * map.pixelsPerMetre() >= min_span_px) continue;
    if (x + inset_px > img.cols - gap) break;
    TopDownMap inset(b.padded(0.15), inset_px, inset_px);
    if (!t.set.empty()) inset.drawPolygon(t.set, set_color, true, 2);
    inset.drawEstimate(t.mean, t.cov, n_sigma, ellipse_color, Marker::Plus, 8, 1);
    if (t.truth) inset.drawTrueTarget(*t.truth, colors::kBlack, 10);
    {
      const TextGroup inner;  // the inset is recorded as one box on the map
      inset.drawScaleBar();
      drawText(inset.image(), t.label, {6, 6 + textSize(t.label, 0.45, 1).height}, 0.45,
               colors::kBlack);
    }
    cv::rectangle(inset.image(), cv::Rect(0, 0, inset_px, inset_px), colors::kGray, 1);
    const cv::Rect where(x, y, inset_px, inset_px);
    inset.image().copyTo(img(where));
    coverText(img, where);
    recordText(img, where, "inset " + t.label);
    x += inset_px + gap;
  }
}

}  // namespace nbv::viz
