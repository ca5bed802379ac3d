#include "nbv/viz/plot.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

#include "nbv/viz/draw.hpp"

namespace nbv::viz {

namespace {

constexpr int kMinSize = 64;
constexpr int kTargetTicks = 8;

struct Style {
  double tick_scale, label_scale, title_scale;
  int pad, tick_len;
};

Style styleFor(int width, int height) {
  const double k = std::clamp(std::min(width / 900.0, height / 600.0), 0.45, 2.5);
  const double kf = std::max(k, 0.75);  // text stays legible on small plots
  return {0.55 * kf, 0.65 * kf, 0.8 * kf, std::max(4, static_cast<int>(std::lround(8 * k))),
          std::max(3, static_cast<int>(std::lround(6 * k)))};
}

struct Range {
  double lo, hi, step;
};

// Axis range: given limits win; missing ones come from the finite data and are rounded outwards
// to a multiple of the 1-2-5 tick step. A zero span is widened so the axis is never degenerate.
Range axisRange(const std::vector<double>& values, std::optional<double> lo_opt,
                std::optional<double> hi_opt) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : values) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  const bool have_data = lo <= hi;
  if (lo_opt && std::isfinite(*lo_opt)) lo = *lo_opt;
  if (hi_opt && std::isfinite(*hi_opt)) hi = *hi_opt;
  if (!have_data) {
    if (!(lo_opt && std::isfinite(*lo_opt))) lo = (hi_opt && std::isfinite(*hi_opt)) ? hi - 1 : 0;
    if (!(hi_opt && std::isfinite(*hi_opt))) hi = lo + 1;
  }
  if (hi < lo) std::swap(lo, hi);
  if (!(hi - lo > 1e-300 * std::max(1.0, std::abs(lo)))) {
    const double pad = lo != 0.0 ? 0.1 * std::abs(lo) : 1.0;
    if (!(lo_opt && std::isfinite(*lo_opt))) lo -= pad;
    if (!(hi_opt && std::isfinite(*hi_opt))) hi += pad;
    if (!(hi > lo)) hi = lo + pad;
  }
  const double step = niceStep(hi - lo, kTargetTicks);
  if (!(lo_opt && std::isfinite(*lo_opt))) lo = std::floor(lo / step + 1e-9) * step;
  if (!(hi_opt && std::isfinite(*hi_opt))) hi = std::ceil(hi / step - 1e-9) * step;
  return {lo, hi, niceStep(hi - lo, kTargetTicks)};
}

}  // namespace

cv::Point2d PlotTransform::toPixel(double x, double y) const {
  const double xs = x * x_scale, ys = y * y_scale;
  const double u = area.x + (xs - x_min) / (x_max - x_min) * (area.width - 1);
  const double v = area.y + (area.height - 1) - (ys - y_min) / (y_max - y_min) * (area.height - 1);
  return {u, v};
}

PlotTransform plotTransform(const std::vector<Series>& series, const PlotOptions& opt) {
  const int width = std::max(kMinSize, opt.width), height = std::max(kMinSize, opt.height);
  std::vector<double> xs, ys;
  for (const auto& s : series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      const double x = s.x[i] * opt.x_scale, y = s.y[i] * opt.y_scale;
      if (!std::isfinite(x) || !std::isfinite(y)) continue;
      xs.push_back(x);
      ys.push_back(y);
    }
  }
  const Range rx = axisRange(xs, opt.x_min, opt.x_max);
  const Range ry = axisRange(ys, opt.y_min, opt.y_max);

  const Style st = styleFor(width, height);
  int tick_w = 0;
  for (double t : ticksIn(ry.lo, ry.hi, ry.step))
    tick_w = std::max(tick_w, textSize(formatTick(t, ry.step), st.tick_scale, 1).width);
  int base = 0;
  const int tick_h = textSize("0", st.tick_scale, 1, &base).height + base;
  const int label_h = textSize("Ag", st.label_scale, 1, &base).height + base;
  const int title_h = textSize("Ag", st.title_scale, 2, &base).height + base;
  int last_x_w = 0;
  const auto xt = ticksIn(rx.lo, rx.hi, rx.step);
  if (!xt.empty()) last_x_w = textSize(formatTick(xt.back(), rx.step), st.tick_scale, 1).width;

  const int left =
      st.pad + (opt.y_label.empty() ? 0 : label_h + st.pad) + tick_w + st.tick_len + st.pad;
  const int bottom =
      st.tick_len + st.pad + tick_h + st.pad + (opt.x_label.empty() ? 0 : label_h + st.pad);
  const int top = opt.title.empty() ? 2 * st.pad : title_h + 2 * st.pad;
  const int right = std::max(2 * st.pad, last_x_w / 2 + st.pad);

  PlotTransform t;
  t.area =
      cv::Rect(left, top, std::max(8, width - left - right), std::max(8, height - top - bottom));
  t.area &= cv::Rect(0, 0, width, height);
  t.x_min = rx.lo;
  t.x_max = rx.hi;
  t.y_min = ry.lo;
  t.y_max = ry.hi;
  t.x_step = rx.step;
  t.y_step = ry.step;
  t.x_scale = opt.x_scale;
  t.y_scale = opt.y_scale;
  return t;
}

cv::Mat linePlot(const std::vector<Series>& series, const PlotOptions& opt,
                 PlotTransform* transform_out) {
  const int width = std::max(kMinSize, opt.width), height = std::max(kMinSize, opt.height);
  cv::Mat img(height, width, CV_8UC3, colors::kWhite);
  const PlotTransform tf = plotTransform(series, opt);
  if (transform_out) *transform_out = tf;
  const Style st = styleFor(width, height);
  const cv::Rect& a = tf.area;
  const auto scaledPixel = [&](double xs, double ys) {
    return tf.toPixel(xs / tf.x_scale, ys / tf.y_scale);
  };

  // Grid, ticks and tick labels.
  int base = 0;
  const int tick_h = textSize("0", st.tick_scale, 1, &base).height;
  for (double x : ticksIn(tf.x_min, tf.x_max, tf.x_step)) {
    const double u = scaledPixel(x, tf.y_min).x;
    drawSegment(img, {u, double(a.y)}, {u, double(a.y + a.height - 1)}, colors::kLightGray, 1);
    drawSegment(img, {u, double(a.y + a.height - 1)}, {u, double(a.y + a.height - 1 + st.tick_len)},
                colors::kBlack, 1);
    const std::string s = formatTick(x, tf.x_step);
    const int w = textSize(s, st.tick_scale, 1).width;
    drawText(img, s,
             {static_cast<int>(std::lround(u)) - w / 2,
              a.y + a.height - 1 + st.tick_len + st.pad + tick_h},
             st.tick_scale, colors::kBlack);
  }
  for (double y : ticksIn(tf.y_min, tf.y_max, tf.y_step)) {
    const double v = scaledPixel(tf.x_min, y).y;
    drawSegment(img, {double(a.x), v}, {double(a.x + a.width - 1), v}, colors::kLightGray, 1);
    drawSegment(img, {double(a.x - st.tick_len), v}, {double(a.x), v}, colors::kBlack, 1);
    const std::string s = formatTick(y, tf.y_step);
    const int w = textSize(s, st.tick_scale, 1).width;
    drawText(img, s,
             {a.x - st.tick_len - st.pad - w, static_cast<int>(std::lround(v)) + tick_h / 2},
             st.tick_scale, colors::kBlack);
  }

  // Series, clipped to the plot area by drawing into its view.
  cv::Mat roi = img(a);
  const cv::Point2d origin(a.x, a.y);
  for (const auto& s : series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    std::vector<cv::Point2d> pts(n);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]))
        pts[i] = {nan, nan};
      else
        pts[i] = tf.toPixel(s.x[i], s.y[i]) - origin;
    }
    const int th = std::max(1, s.thickness);
    drawPolyline(roi, pts, s.color, th, s.dashed);
    for (std::size_t i = 0; i < n; ++i) {  // isolated points would be invisible as lines
      const bool prev = i > 0 && std::isfinite(pts[i - 1].x);
      const bool next = i + 1 < n && std::isfinite(pts[i + 1].x);
      if (std::isfinite(pts[i].x) && !prev && !next)
        drawMarker(roi, pts[i], Marker::FilledCircle, s.color, 2 * th + 3);
    }
  }
  cv::rectangle(img, a, colors::kBlack, 1);

  // Title, axis labels.
  if (!opt.title.empty()) {
    const cv::Size ts = textSize(opt.title, st.title_scale, 2, &base);
    drawText(img, opt.title, {a.x + (a.width - ts.width) / 2, st.pad + ts.height}, st.title_scale,
             colors::kBlack, 2);
  }
  if (!opt.x_label.empty()) {
    const cv::Size ls = textSize(opt.x_label, st.label_scale, 1, &base);
    drawText(img, opt.x_label, {a.x + (a.width - ls.width) / 2, height - st.pad - base},
             st.label_scale, colors::kBlack);
  }
  if (!opt.y_label.empty()) {
    const cv::Size ls = textSize(opt.y_label, st.label_scale, 1, &base);
    cv::Mat strip(ls.height + base + 2, ls.width + 2, CV_8UC3, colors::kWhite);
    drawText(strip, opt.y_label, {1, ls.height + 1}, st.label_scale, colors::kBlack);
    cv::Mat rotated;
    cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x0 = st.pad;
    const int y0 = a.y + (a.height - rotated.rows) / 2;
    const cv::Rect dst =
        cv::Rect(x0, y0, rotated.cols, rotated.rows) & cv::Rect(0, 0, width, height);
    if (dst.area() > 0)
      rotated(cv::Rect(dst.x - x0, dst.y - y0, dst.width, dst.height)).copyTo(img(dst));
  }

  // Legend: in the corner of the plot area that hides the fewest data points.
  std::vector<const Series*> named;
  for (const auto& s : series)
    if (!s.name.empty()) named.push_back(&s);
  if (opt.legend && !named.empty()) {
    const int sample = static_cast<int>(std::lround(44 * st.tick_scale / 0.55));
    int text_w = 0, line_h = 0;
    for (const Series* s : named) {
      const cv::Size ts = textSize(s->name, st.tick_scale, 1, &base);
      text_w = std::max(text_w, ts.width);
      line_h = std::max(line_h, ts.height + base);
    }
    line_h += st.pad;
    const int bw = st.pad + sample + st.pad + text_w + st.pad;
    const int bh = st.pad + line_h * static_cast<int>(named.size());
    const int m = st.pad;
    const cv::Rect corners[4] = {
        {a.x + a.width - bw - m, a.y + m, bw, bh},                  // upper right
        {a.x + m, a.y + m, bw, bh},                                 // upper left
        {a.x + a.width - bw - m, a.y + a.height - bh - m, bw, bh},  // lower right
        {a.x + m, a.y + a.height - bh - m, bw, bh}};                // lower left
    // Rasterize the curves into a mask and count the covered pixels under each candidate.
    cv::Mat mask(img.size(), CV_8UC1, cv::Scalar(0));
    for (const auto& s : series) {
      const std::size_t n = std::min(s.x.size(), s.y.size());
      std::vector<cv::Point2d> pts(n);
      for (std::size_t i = 0; i < n; ++i) pts[i] = tf.toPixel(s.x[i], s.y[i]);
      drawPolyline(mask, pts, cv::Scalar(255), std::max(1, s.thickness) + 2, false);
      for (const auto& p : pts) drawMarker(mask, p, Marker::FilledCircle, cv::Scalar(255), 6);
    }
    int best = 0, best_hits = -1;
    for (int c = 0; c < 4; ++c) {
      const cv::Rect r = corners[c] & cv::Rect(0, 0, img.cols, img.rows);
      const int hits = r.area() > 0 ? cv::countNonZero(mask(r)) : 0;
      if (best_hits < 0 || hits < best_hits) {
        best_hits = hits;
        best = c;
      }
    }
    const cv::Rect box = corners[best];
    cv::rectangle(img, box, colors::kWhite, cv::FILLED);
    cv::rectangle(img, box, colors::kGray, 1);
    for (std::size_t i = 0; i < named.size(); ++i) {
      const int row_mid = box.y + st.pad + static_cast<int>(i) * line_h + (line_h - st.pad) / 2;
      const double y = row_mid;
      drawPolyline(img, {{double(box.x + st.pad), y}, {double(box.x + st.pad + sample), y}},
                   named[i]->color, std::max(1, named[i]->thickness), named[i]->dashed);
      const cv::Size ts = textSize(named[i]->name, st.tick_scale, 1, &base);
      drawText(img, named[i]->name, {box.x + 2 * st.pad + sample, row_mid + ts.height / 2},
               st.tick_scale, colors::kBlack);
    }
  }
  return img;
}

}  // namespace nbv::viz
