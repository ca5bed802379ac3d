#include "nbv/viz/plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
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

// Log axis range in decades: given positive limits win; missing ones come from the positive
// data, rounded outwards to a decade. Returns displayed values (10^k) and the tick step in decades.
Range logRange(const std::vector<double>& values, std::optional<double> lo_opt,
               std::optional<double> hi_opt) {
  std::vector<double> logs;
  for (double v : values)
    if (v > 0.0) logs.push_back(std::log10(v));
  const auto positive = [](std::optional<double> o) {
    return o && std::isfinite(*o) && *o > 0.0 ? std::optional<double>(std::log10(*o))
                                              : std::optional<double>();
  };
  const std::optional<double> lo_log = positive(lo_opt), hi_log = positive(hi_opt);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : logs) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(lo <= hi)) lo = hi = 0.0;
  lo = lo_log ? *lo_log : std::floor(lo + 1e-9);
  hi = hi_log ? *hi_log : std::ceil(hi - 1e-9);
  if (hi < lo) std::swap(lo, hi);
  if (hi - lo < 1.0) {
    if (!hi_log)
      hi = lo + 1.0;
    else if (!lo_log)
      lo = hi - 1.0;
  }
  if (!(hi > lo)) hi = lo + 1.0;
  const double step = std::max(1.0, std::ceil((hi - lo) / kTargetTicks));
  return {std::pow(10.0, lo), std::pow(10.0, hi), step};
}

// The displayed y value as a fraction of the axis height (0 at y_min, 1 at y_max).
double yFraction(const PlotTransform& t, double ys) {
  if (!t.log_y) return (ys - t.y_min) / (t.y_max - t.y_min);
  if (!(ys > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return (std::log10(ys) - std::log10(t.y_min)) / (std::log10(t.y_max) - std::log10(t.y_min));
}

// Unlabelled minor ticks of a log axis: 2..9 times each decade, when it spans <= 5 decades.
std::vector<double> minorLogTicks(const PlotTransform& t) {
  std::vector<double> out;
  const double lo = std::log10(t.y_min), hi = std::log10(t.y_max);
  if (!t.log_y || hi - lo > 5.0) return out;
  for (double k = std::floor(lo); k <= hi; k += 1.0)
    for (int m = 2; m <= 9; ++m) {
      const double v = m * std::pow(10.0, k);
      if (v > t.y_min * (1 + 1e-9) && v < t.y_max * (1 - 1e-9)) out.push_back(v);
    }
  return out;
}

std::string decadeLabel(double y) {
  const int k = static_cast<int>(std::lround(std::log10(y)));
  char buf[32];
  if (k >= -4 && k <= 5)
    std::snprintf(buf, sizeof(buf), "%.*f", std::max(0, -k), std::pow(10.0, k));
  else
    std::snprintf(buf, sizeof(buf), "1e%d", k);
  return buf;
}

struct Margins {
  int left, right, top, bottom;
};

Margins plotMargins(const PlotTransform& t, const PlotOptions& opt, const Style& st) {
  int tick_w = 0;
  for (double y : t.yTicks())
    tick_w = std::max(tick_w, textSize(t.yTickLabel(y), st.tick_scale, 1).width);
  int base = 0;
  const int tick_h = textSize("0", st.tick_scale, 1, &base).height + base;
  const int label_h = textSize("Ag", st.label_scale, 1, &base).height + base;
  const int title_h = textSize("Ag", st.title_scale, 2, &base).height + base;
  int last_x_w = 0;
  const auto xt = ticksIn(t.x_min, t.x_max, t.x_step);
  if (!xt.empty()) last_x_w = textSize(formatTick(xt.back(), t.x_step), st.tick_scale, 1).width;
  Margins m;
  m.left = st.pad + (opt.y_label.empty() ? 0 : label_h + st.pad) + tick_w + st.tick_len + st.pad;
  m.bottom = st.tick_len + st.pad + tick_h + st.pad + (opt.x_label.empty() ? 0 : label_h + st.pad);
  m.top = opt.title.empty() ? 2 * st.pad : title_h + 2 * st.pad;
  m.right = std::max(2 * st.pad, last_x_w / 2 + st.pad);
  return m;
}

// Grid lines, ticks and tick labels of both axes.
void drawAxes(cv::Mat& img, const PlotTransform& tf, const Style& st) {
  const cv::Rect& a = tf.area;
  const double bottom = a.y + a.height - 1;
  int base = 0;
  const int tick_h = textSize("0", st.tick_scale, 1, &base).height;
  for (double x : ticksIn(tf.x_min, tf.x_max, tf.x_step)) {
    const double u = tf.toPixel(x / tf.x_scale, tf.y_min / tf.y_scale).x;
    drawSegment(img, {u, double(a.y)}, {u, bottom}, colors::kLightGray, 1);
    drawSegment(img, {u, bottom}, {u, bottom + st.tick_len}, colors::kBlack, 1);
    const std::string s = formatTick(x, tf.x_step);
    const int w = textSize(s, st.tick_scale, 1).width;
    drawText(img, s,
             {static_cast<int>(std::lround(u)) - w / 2,
              a.y + a.height - 1 + st.tick_len + st.pad + tick_h},
             st.tick_scale, colors::kBlack);
  }
  for (double y : minorLogTicks(tf)) {
    const double v = tf.toPixel(tf.x_min / tf.x_scale, y / tf.y_scale).y;
    drawSegment(img, {double(a.x), v}, {double(a.x + a.width - 1), v}, cv::Scalar(240, 240, 240),
                1);
    drawSegment(img, {double(a.x - st.tick_len / 2), v}, {double(a.x), v}, colors::kBlack, 1);
  }
  for (double y : tf.yTicks()) {
    const double v = tf.toPixel(tf.x_min / tf.x_scale, y / tf.y_scale).y;
    drawSegment(img, {double(a.x), v}, {double(a.x + a.width - 1), v}, colors::kLightGray, 1);
    drawSegment(img, {double(a.x - st.tick_len), v}, {double(a.x), v}, colors::kBlack, 1);
    const std::string s = tf.yTickLabel(y);
    const int w = textSize(s, st.tick_scale, 1).width;
    drawText(img, s,
             {a.x - st.tick_len - st.pad - w, static_cast<int>(std::lround(v)) + tick_h / 2},
             st.tick_scale, colors::kBlack);
  }
}

std::vector<cv::Point2d> seriesPixels(const Series& s, const PlotTransform& tf,
                                      cv::Point2d origin) {
  const std::size_t n = std::min(s.x.size(), s.y.size());
  std::vector<cv::Point2d> pts(n);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2d p = tf.toPixel(s.x[i], s.y[i]);
    pts[i] = std::isfinite(s.x[i]) && std::isfinite(s.y[i]) && std::isfinite(p.y)
                 ? p - origin
                 : cv::Point2d(nan, nan);
  }
  return pts;
}

// The bands of the series (under every line): each stretch of finite band points is filled as
// one polygon, its upper edge forwards and its lower edge back, blended into the plot area.
void drawBands(cv::Mat& img, const PlotTransform& tf, const std::vector<Series>& series) {
  cv::Mat roi = img(tf.area);
  for (const auto& s : series) {
    const std::size_t n = std::min({s.x.size(), s.band_low.size(), s.band_high.size()});
    if (n == 0) continue;
    const Series lo{"", s.x, s.band_low}, hi{"", s.x, s.band_high};
    const cv::Point2d origin(tf.area.x, tf.area.y);
    const std::vector<cv::Point2d> pl = seriesPixels(lo, tf, origin),
                                   ph = seriesPixels(hi, tf, origin);
    std::vector<std::vector<cv::Point>> polys;
    std::vector<cv::Point> upper, lower;
    auto flush = [&] {
      if (upper.size() >= 2) {
        std::vector<cv::Point> poly(upper);
        poly.insert(poly.end(), lower.rbegin(), lower.rend());
        polys.push_back(std::move(poly));
      }
      upper.clear();
      lower.clear();
    };
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(pl[i].x) || !std::isfinite(ph[i].x)) {
        flush();
        continue;
      }
      upper.emplace_back(static_cast<int>(std::lround(ph[i].x)),
                         static_cast<int>(std::lround(ph[i].y)));
      lower.emplace_back(static_cast<int>(std::lround(pl[i].x)),
                         static_cast<int>(std::lround(pl[i].y)));
    }
    flush();
    if (polys.empty()) continue;
    cv::Mat overlay = roi.clone();
    cv::fillPoly(overlay, polys, s.color, cv::LINE_AA);
    const double a = std::clamp(s.band_alpha, 0.0, 1.0);
    cv::addWeighted(overlay, a, roi, 1.0 - a, 0.0, roi);
  }
}

// Series, clipped to the plot area by drawing into its view.
void drawSeries(cv::Mat& img, const PlotTransform& tf, const std::vector<Series>& series) {
  drawBands(img, tf, series);
  cv::Mat roi = img(tf.area);
  for (const auto& s : series) {
    const std::vector<cv::Point2d> pts = seriesPixels(s, tf, cv::Point2d(tf.area.x, tf.area.y));
    const int th = std::max(1, s.thickness);
    drawPolyline(roi, pts, s.color, th, s.dashed);
    for (std::size_t i = 0; i < pts.size(); ++i) {  // isolated points would be invisible as lines
      const bool prev = i > 0 && std::isfinite(pts[i - 1].x);
      const bool next = i + 1 < pts.size() && std::isfinite(pts[i + 1].x);
      if (std::isfinite(pts[i].x) && !prev && !next)
        drawMarker(roi, pts[i], Marker::FilledCircle, s.color, 2 * th + 3);
    }
  }
}

// Title above the plot area, x label below it, y label rotated along the left edge.
void drawLabels(cv::Mat& img, const PlotTransform& tf, const PlotOptions& opt, const Style& st) {
  const cv::Rect& a = tf.area;
  int base = 0;
  if (!opt.title.empty()) {  // centred on the plot area, shrunk to fit the image
    double fs = st.title_scale;
    cv::Size ts = textSize(opt.title, fs, 2, &base);
    while (ts.width > img.cols - 2 * st.pad && fs > 0.3) {
      fs *= 0.95;
      ts = textSize(opt.title, fs, 2, &base);
    }
    const int x = std::clamp(a.x + (a.width - ts.width) / 2, st.pad,
                             std::max(st.pad, img.cols - st.pad - ts.width));
    drawText(img, opt.title, {x, st.pad + ts.height}, fs, colors::kBlack, 2);
  }
  if (!opt.x_label.empty()) {
    const cv::Size ls = textSize(opt.x_label, st.label_scale, 1, &base);
    drawText(img, opt.x_label, {a.x + (a.width - ls.width) / 2, img.rows - st.pad - base},
             st.label_scale, colors::kBlack);
  }
  if (!opt.y_label.empty()) {
    const cv::Size ls = textSize(opt.y_label, st.label_scale, 1, &base);
    cv::Mat strip(ls.height + base + 2, ls.width + 2, CV_8UC3, colors::kWhite);
    {
      const TextGroup rotated_later;  // recorded below where it lands
      drawText(strip, opt.y_label, {1, ls.height + 1}, st.label_scale, colors::kBlack);
    }
    cv::Mat rotated;
    cv::rotate(strip, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
    const int x0 = st.pad;
    const int y0 = a.y + (a.height - rotated.rows) / 2;
    const cv::Rect dst =
        cv::Rect(x0, y0, rotated.cols, rotated.rows) & cv::Rect(0, 0, img.cols, img.rows);
    if (dst.area() > 0) {
      rotated(cv::Rect(dst.x - x0, dst.y - y0, dst.width, dst.height)).copyTo(img(dst));
      recordText(img, cv::Rect(x0 + 1, y0 + 1, ls.height + base, ls.width), opt.y_label);
    }
  }
}

// Legend: in the corner of the plot area that hides the fewest data points.
void drawPlotLegend(cv::Mat& img, const PlotTransform& tf, const Style& st,
                    const std::vector<Series>& series) {
  std::vector<const Series*> named;
  for (const auto& s : series)
    if (!s.name.empty()) named.push_back(&s);
  if (named.empty()) return;
  const cv::Rect& a = tf.area;
  const int sample = static_cast<int>(std::lround(44 * st.tick_scale / 0.55));
  int text_w = 0, line_h = 0, base = 0;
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
    const std::vector<cv::Point2d> pts = seriesPixels(s, tf, {0, 0});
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
  recordText(img, box, "legend");
  const TextGroup rows;  // the legend box above stands for its rows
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

}  // namespace

cv::Point2d PlotTransform::toPixel(double x, double y) const {
  const double xs = x * x_scale, ys = y * y_scale;
  const double u = area.x + (xs - x_min) / (x_max - x_min) * (area.width - 1);
  const double v = area.y + (area.height - 1) - yFraction(*this, ys) * (area.height - 1);
  return {u, v};
}

std::vector<double> PlotTransform::yTicks() const {
  if (!log_y) return ticksIn(y_min, y_max, y_step);
  std::vector<double> out;
  const double lo = std::log10(y_min), hi = std::log10(y_max);
  const double step = std::max(1.0, y_step);
  for (double k = std::ceil(lo - 1e-9); k <= hi + 1e-9; k += step) out.push_back(std::pow(10.0, k));
  return out;
}

std::string PlotTransform::yTickLabel(double y) const {
  return log_y ? decadeLabel(y) : formatTick(y, y_step);
}

PlotTransform plotTransform(const std::vector<Series>& series, const PlotOptions& opt) {
  const int width = std::max(kMinSize, opt.width), height = std::max(kMinSize, opt.height);
  std::vector<double> xs, ys;
  for (const auto& s : series)
    for (const std::vector<double>* values : {&s.y, &s.band_low, &s.band_high}) {
      const std::size_t n = std::min(s.x.size(), values->size());
      for (std::size_t i = 0; i < n; ++i) {
        const double x = s.x[i] * opt.x_scale, y = (*values)[i] * opt.y_scale;
        if (!std::isfinite(x) || !std::isfinite(y)) continue;
        xs.push_back(x);
        ys.push_back(y);
      }
    }
  const Range rx = axisRange(xs, opt.x_min, opt.x_max);
  const Range ry =
      opt.log_y ? logRange(ys, opt.y_min, opt.y_max) : axisRange(ys, opt.y_min, opt.y_max);
  PlotTransform t;
  t.x_min = rx.lo;
  t.x_max = rx.hi;
  t.y_min = ry.lo;
  t.y_max = ry.hi;
  t.x_step = rx.step;
  t.y_step = ry.step;
  t.x_scale = opt.x_scale;
  t.y_scale = opt.y_scale;
  t.log_y = opt.log_y;
  const Margins m = plotMargins(t, opt, styleFor(width, height));
  t.area = cv::Rect(m.left, m.top, std::max(8, width - m.left - m.right),
                    std::max(8, height - m.top - m.bottom));
  t.area &= cv::Rect(0, 0, width, height);
  return t;
}

cv::Mat linePlot(const std::vector<Series>& series, const PlotOptions& opt,
                 PlotTransform* transform_out) {
  const int width = std::max(kMinSize, opt.width), height = std::max(kMinSize, opt.height);
  cv::Mat img(height, width, CV_8UC3, colors::kWhite);
  const PlotTransform tf = plotTransform(series, opt);
  if (transform_out) *transform_out = tf;
  const Style st = styleFor(width, height);
  drawAxes(img, tf, st);
  drawSeries(img, tf, series);
  cv::rectangle(img, tf.area, colors::kBlack, 1);
  drawLabels(img, tf, opt, st);
  if (opt.legend) drawPlotLegend(img, tf, st, series);
  return img;
}

}  // namespace nbv::viz
