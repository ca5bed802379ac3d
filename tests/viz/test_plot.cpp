#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <opencv2/core.hpp>

#include "nbv/viz/draw.hpp"
#include "nbv/viz/plot.hpp"

namespace nbv::viz {
namespace {

const cv::Scalar kSeriesColor(255, 0, 0);  // pure blue: nothing else in a plot uses it

bool isColor(const cv::Vec3b& px, const cv::Scalar& c, int tol = 30) {
  for (int i = 0; i < 3; ++i)
    if (std::abs(px[i] - static_cast<int>(c[i])) > tol) return false;
  return true;
}

// True when some pixel within `r` of p has the colour.
bool colorNear(const cv::Mat& img, cv::Point2d p, const cv::Scalar& c, int r = 1) {
  const int u = static_cast<int>(std::lround(p.x)), v = static_cast<int>(std::lround(p.y));
  for (int dv = -r; dv <= r; ++dv)
    for (int du = -r; du <= r; ++du) {
      const int x = u + du, y = v + dv;
      if (x >= 0 && y >= 0 && x < img.cols && y < img.rows && isColor(img.at<cv::Vec3b>(y, x), c))
        return true;
    }
  return false;
}

int countColor(const cv::Mat& img, const cv::Scalar& c) {
  int n = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) n += isColor(img.at<cv::Vec3b>(y, x), c, 10);
  return n;
}

Series line(std::vector<double> x, std::vector<double> y, int thickness = 3) {
  Series s;
  s.name = "curve";
  s.x = std::move(x);
  s.y = std::move(y);
  s.color = kSeriesColor;
  s.thickness = thickness;
  return s;
}

TEST(Plot, ImageHasTheRequestedSizeAndType) {
  for (auto [w, h] : {std::pair{900, 600}, std::pair{640, 480}, std::pair{1200, 300}}) {
    PlotOptions opt;
    opt.width = w;
    opt.height = h;
    opt.title = "t";
    opt.x_label = "distance travelled [cm]";
    opt.y_label = "mean error [mm]";
    const cv::Mat img = linePlot({line({0, 1, 2}, {0, 1, 4})}, opt);
    EXPECT_EQ(img.cols, w);
    EXPECT_EQ(img.rows, h);
    EXPECT_EQ(img.type(), CV_8UC3);
  }
}

TEST(Plot, SeriesColourIsDrawnWhereTheDataAre) {
  PlotOptions opt;
  opt.legend = false;
  PlotTransform tf;
  const std::vector<double> x = {0.0, 1.0, 2.0, 3.0, 4.0}, y = {1.0, 3.0, 2.0, 5.0, 4.0};
  const cv::Mat img = linePlot({line(x, y)}, opt, &tf);
  // The transform's plot area lies inside the image and every data point maps inside it.
  EXPECT_TRUE((tf.area & cv::Rect(0, 0, img.cols, img.rows)) == tf.area);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const cv::Point2d p = tf.toPixel(x[i], y[i]);
    EXPECT_TRUE(tf.area.contains(cv::Point(static_cast<int>(p.x), static_cast<int>(p.y))));
    EXPECT_TRUE(colorNear(img, p, kSeriesColor)) << "point " << i;
  }
  // The middle of a segment is drawn too; a point far from the curve is not.
  EXPECT_TRUE(colorNear(img, 0.5 * (tf.toPixel(1, 3) + tf.toPixel(2, 2)), kSeriesColor));
  EXPECT_FALSE(colorNear(img, tf.toPixel(0.5, 4.5), kSeriesColor, 3));
  // Larger y is higher in the image, larger x further right.
  EXPECT_LT(tf.toPixel(0, 5).y, tf.toPixel(0, 1).y);
  EXPECT_GT(tf.toPixel(4, 0).x, tf.toPixel(0, 0).x);
}

TEST(Plot, ScalesChangeTheAxesNotWhereTheCurveLands) {
  PlotOptions opt;
  opt.legend = false;
  opt.y_scale = 100.0;  // metres shown as centimetres
  PlotTransform tf;
  const std::vector<double> x = {0.0, 0.05, 0.1}, y = {0.002, 0.001, 0.0005};
  const cv::Mat img = linePlot({line(x, y)}, opt, &tf);
  EXPECT_LE(tf.y_min, 0.0005 * 100.0 + 1e-12);
  EXPECT_GE(tf.y_max, 0.002 * 100.0 - 1e-12);
  EXPECT_GT(tf.y_max, 0.1);  // the axis is in the displayed (scaled) unit
  for (std::size_t i = 0; i < x.size(); ++i)
    EXPECT_TRUE(colorNear(img, tf.toPixel(x[i], y[i]), kSeriesColor)) << i;
}

TEST(Plot, GivenLimitsAreUsedAndDataOutsideAreClipped) {
  PlotOptions opt;
  opt.legend = false;
  opt.x_min = 0.0;
  opt.x_max = 10.0;
  opt.y_min = 0.0;
  opt.y_max = 1.0;
  PlotTransform tf;
  const cv::Mat img = linePlot({line({-100, 5, 100}, {-50, 0.5, 1e9})}, opt, &tf);
  EXPECT_DOUBLE_EQ(tf.x_min, 0.0);
  EXPECT_DOUBLE_EQ(tf.x_max, 10.0);
  EXPECT_DOUBLE_EQ(tf.y_min, 0.0);
  EXPECT_DOUBLE_EQ(tf.y_max, 1.0);
  EXPECT_TRUE(colorNear(img, tf.toPixel(5, 0.5), kSeriesColor));
  // Nothing of the series outside the plot area.
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (!tf.area.contains({x, y})) {
        ASSERT_FALSE(isColor(img.at<cv::Vec3b>(y, x), kSeriesColor, 10)) << x << "," << y;
      }
}

TEST(Plot, NaNBreaksTheLine) {
  PlotOptions opt;
  opt.legend = false;
  PlotTransform tf;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Without the gap, the segment (1, 0) - (3, 0) would pass through (2, 0).
  const cv::Mat img = linePlot({line({0, 1, 2, 3, 4}, {0, 0, nan, 0, 4})}, opt, &tf);
  EXPECT_TRUE(colorNear(img, tf.toPixel(0.5, 0), kSeriesColor));
  EXPECT_TRUE(colorNear(img, tf.toPixel(3.5, 2), kSeriesColor));
  EXPECT_FALSE(colorNear(img, tf.toPixel(2, 0), kSeriesColor, 2));
  EXPECT_FALSE(colorNear(img, tf.toPixel(1.5, 0), kSeriesColor, 2));
}

TEST(Plot, BandIsFilledBetweenItsEdgesUnderTheLineAndCountsForTheAxis) {
  PlotOptions opt;
  opt.legend = false;
  PlotTransform tf;
  Series s = line({0, 1, 2, 3, 4}, {1, 1, 1, 1, 1});
  s.band_low = {0.5, 0.5, 0.5, 0.5, 0.5};
  s.band_high = {2, 2, 2, 2, 6};  // above every y: the axis must reach it
  s.band_alpha = 0.5;
  const cv::Mat img = linePlot({s}, opt, &tf);
  EXPECT_GE(tf.y_max, 6.0);
  EXPECT_LE(tf.y_min, 0.5);
  // Inside the band (away from the line): the series colour half blended into white.
  const cv::Scalar half(255, 127, 127);
  const cv::Point2d in = tf.toPixel(1.5, 1.6), below = tf.toPixel(1.5, 0.2),
                    above = tf.toPixel(1.5, 2.8);
  EXPECT_TRUE(isColor(img.at<cv::Vec3b>(static_cast<int>(in.y), static_cast<int>(in.x)), half))
      << img.at<cv::Vec3b>(static_cast<int>(in.y), static_cast<int>(in.x));
  EXPECT_FALSE(colorNear(img, below, half, 2));
  EXPECT_FALSE(colorNear(img, above, half, 2));
  // The line is drawn over the band in its full colour.
  EXPECT_TRUE(colorNear(img, tf.toPixel(1.5, 1.0), kSeriesColor));
  // A NaN edge breaks the band: nothing filled around x = 2 when its lower edge is missing.
  s.band_low[2] = std::numeric_limits<double>::quiet_NaN();
  s.y = {std::numeric_limits<double>::quiet_NaN()};
  const cv::Mat gap = linePlot({s}, opt, &tf);
  EXPECT_FALSE(colorNear(gap, tf.toPixel(2.0, 1.6), half, 1));
  EXPECT_TRUE(colorNear(gap, tf.toPixel(0.5, 1.6), half, 1));
}

TEST(Plot, DegenerateInputsDoNotCrash) {
  PlotOptions opt;
  opt.title = "degenerate";
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::vector<std::vector<Series>> cases = {
      {},
      {line({}, {})},
      {line({1.0}, {2.0})},
      {line({nan, nan}, {nan, nan})},
      {line({1, 2, 3}, {inf, -inf, nan})},
      {line({1, 2, 3}, {5, 5, 5})},
      {line({1, 2, 3}, {0, 0})},  // mismatched lengths: the shorter wins
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    PlotTransform tf;
    const cv::Mat img = linePlot(cases[i], opt, &tf);
    EXPECT_EQ(img.size(), cv::Size(opt.width, opt.height)) << i;
    EXPECT_LT(tf.x_min, tf.x_max) << i;
    EXPECT_LT(tf.y_min, tf.y_max) << i;
  }
  // A single point is visible as a dot.
  PlotTransform tf;
  opt.legend = false;
  const cv::Mat img = linePlot({line({1.0}, {2.0})}, opt, &tf);
  EXPECT_TRUE(colorNear(img, tf.toPixel(1.0, 2.0), kSeriesColor));
  // Tiny images are raised to the minimum size instead of failing.
  opt.width = 1;
  opt.height = 0;
  EXPECT_FALSE(linePlot({line({0, 1}, {0, 1})}, opt).empty());
}

TEST(Plot, LegendShowsTheSeriesColour) {
  PlotOptions opt;
  const Series s = line({0, 1}, {0, 0.2}, 2);
  opt.legend = false;
  const int without = countColor(linePlot({s}, opt), kSeriesColor);
  opt.legend = true;
  const int with = countColor(linePlot({s}, opt), kSeriesColor);
  EXPECT_GT(with, without + 20);
}

TEST(Ticks, NiceStepIsOneTwoOrFiveTimesAPowerOfTen) {
  for (double span : {1e-5, 3.3e-4, 0.07, 0.15, 1.0, 2.4, 7.0, 13.0, 99.0, 1234.0, 1e6}) {
    for (int target : {3, 5, 7, 10}) {
      const double step = niceStep(span, target);
      ASSERT_GT(step, 0.0);
      EXPECT_LE(span / step, target * (1 + 1e-9)) << span << " " << target;
      EXPECT_GT(span / step, target / 2.5 - 1e-9) << span << " " << target;
      const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
      const bool ok = std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
                      std::abs(mantissa - 5) < 1e-9 || std::abs(mantissa - 10) < 1e-9;
      EXPECT_TRUE(ok) << "step " << step;
    }
  }
}

TEST(Ticks, TicksAreMultiplesInsideTheRangeAndFormatCleanly) {
  const auto t = ticksIn(-0.13, 0.42, 0.1);
  ASSERT_EQ(t.size(), 6u);  // -0.1, 0, 0.1, 0.2, 0.3, 0.4
  EXPECT_NEAR(t.front(), -0.1, 1e-12);
  EXPECT_NEAR(t.back(), 0.4, 1e-12);
  EXPECT_EQ(formatTick(0.30000000000000004, 0.1), "0.3");
  EXPECT_EQ(formatTick(1e-17, 0.1), "0");
  EXPECT_EQ(formatTick(1500, 500), "1500");
  EXPECT_EQ(formatTick(0.5002, 0.0001), "0.5002");
  EXPECT_EQ(formatLength(0.5), "50 cm");
  EXPECT_EQ(formatLength(2.0), "2 m");
  EXPECT_EQ(formatLength(0.002), "2 mm");
  EXPECT_EQ(formatLength(5e-4), "0.5 mm");
  EXPECT_EQ(formatLength(5e-5), "50 um");
}

}  // namespace
}  // namespace nbv::viz
