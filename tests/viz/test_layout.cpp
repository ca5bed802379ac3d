// Layout of the figures: every text box placed by the plots, maps and annotated frames lies in
// its image and meets no other (recorded with viz::TextLayout), and the log axis of linePlot.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "nbv/viz/draw.hpp"
#include "nbv/viz/frame.hpp"
#include "nbv/viz/map.hpp"
#include "nbv/viz/plot.hpp"
#include "viz/layout_check.hpp"

namespace nbv::viz {
namespace {

std::vector<Series> twoFusionCurves() {
  std::vector<Series> s;
  const char* names[] = {"supremum (kalman)", "centroid (kalman)", "supremum (cells)",
                         "centroid (cells)"};
  for (int c = 0; c < 4; ++c) {
    Series ser{names[c], {}, {}, colors::palette(static_cast<std::size_t>(c % 2))};
    ser.dashed = c >= 2;
    for (int j = 0; j <= 150; ++j) {
      ser.x.push_back(j * 1e-3);
      const double scale = c >= 2 ? 1e-5 : 2e-3;  // cells ~ 300x below kalman
      ser.y.push_back(scale * (1.0 + 0.3 * c) / (1.0 + 0.05 * j));
    }
    s.push_back(ser);
  }
  return s;
}

PlotOptions fig4Options(bool log_y) {
  PlotOptions po;
  po.title = "Mean target error vs distance (3 trials)";
  po.x_label = "distance traveled [cm]";
  po.y_label = "mean error per target [mm], log scale";
  po.x_scale = 100;
  po.y_scale = 1000;
  po.x_min = 0;
  po.x_max = 15;
  po.log_y = log_y;
  return po;
}

TEST(Layout, LinePlotTextBoxesDoNotOverlap) {
  for (bool log_y : {false, true})
    for (cv::Size size : {cv::Size(900, 600), cv::Size(640, 420), cv::Size(1600, 1000)}) {
      TextLayout layout;
      PlotOptions po = fig4Options(log_y);
      po.width = size.width;
      po.height = size.height;
      const cv::Mat img = linePlot(twoFusionCurves(), po);
      const auto boxes = layout.on(img);
      // Ticks on both axes, the title, both axis labels and the legend were recorded.
      EXPECT_GE(boxes.size(), 10u);
      int legends = 0;
      for (const auto& b : boxes) legends += b.text == "legend";
      EXPECT_EQ(legends, 1);
      expectTidyLayout(boxes, "linePlot " + std::to_string(size.width) + (log_y ? " log" : ""));
    }
}

TEST(Layout, LogAxisHasDecadeTicksAndMapsLogarithmically) {
  Series s{"", {0.0, 1.0, 2.0}, {2e-6, 3e-5, 4e-3}, colors::kBlack};
  PlotOptions po;
  po.log_y = true;
  po.y_scale = 1000;  // displayed 2e-3 ... 4
  const PlotTransform t = plotTransform({s}, po);
  EXPECT_TRUE(t.log_y);
  EXPECT_NEAR(t.y_min, 1e-3, 1e-15);  // rounded outwards to decades
  EXPECT_NEAR(t.y_max, 10.0, 1e-12);
  const auto ticks = t.yTicks();
  ASSERT_EQ(ticks.size(), 5u);
  for (std::size_t i = 0; i < ticks.size(); ++i) {
    EXPECT_NEAR(std::log10(ticks[i]), -3.0 + static_cast<double>(i), 1e-9);
    if (i > 0) {
      EXPECT_GT(ticks[i], ticks[i - 1]);
    }
    // Tick pixels are equally spaced and go up with the value.
    if (i > 1) {
      const double v0 = t.toPixel(0, ticks[i - 2] / 1000).y,
                   v1 = t.toPixel(0, ticks[i - 1] / 1000).y, v2 = t.toPixel(0, ticks[i] / 1000).y;
      EXPECT_LT(v1, v0);
      EXPECT_NEAR(v1 - v2, v0 - v1, 1e-9);
    }
  }
  EXPECT_EQ(t.yTickLabel(1e-3), "0.001");
  EXPECT_EQ(t.yTickLabel(1.0), "1");
  EXPECT_EQ(t.yTickLabel(10.0), "10");
  // 10^-0.5 (displayed) lies at (-0.5 - (-3)) / 4 of the height above the bottom.
  const double bottom = t.area.y + t.area.height - 1;
  const double expected = bottom - (2.5 / 4.0) * (t.area.height - 1);
  EXPECT_NEAR(t.toPixel(0, std::pow(10.0, -0.5) / 1000).y, expected, 1e-9);
  EXPECT_NEAR(t.toPixel(0, 1e-6).y, bottom, 1e-9);  // displayed 1e-3: the bottom edge
  EXPECT_TRUE(std::isnan(t.toPixel(0, 0.0).y));     // log of 0: a gap
  EXPECT_TRUE(std::isnan(t.toPixel(0, -1.0).y));
  EXPECT_EQ(PlotTransform{}.yTickLabel(0.5), formatTick(0.5, 0.2));
  const PlotTransform wide = plotTransform({Series{"", {0, 1}, {1e-12, 1e3}}}, po);
  const auto wt = wide.yTicks();  // 15+ decades: a step of several decades, still increasing
  ASSERT_GE(wt.size(), 2u);
  EXPECT_LE(wt.size(), 9u);
  for (std::size_t i = 1; i < wt.size(); ++i) EXPECT_GT(wt[i], wt[i - 1]);
  EXPECT_EQ(wide.yTickLabel(1e-9), "1e-9");
}

TEST(Layout, LogPlotDrawsOnlyPositiveValues) {
  Series s{"", {0.0, 1.0, 2.0, 3.0}, {1e-3, 0.0, 1e-2, 1e-1}, cv::Scalar(255, 0, 0), 3};
  PlotOptions po;
  po.log_y = true;
  PlotTransform t;
  const cv::Mat img = linePlot({s}, po, &t);
  EXPECT_NEAR(t.y_min, 1e-3, 1e-15);
  EXPECT_NEAR(t.y_max, 1e-1, 1e-15);
  // The segment from 1e-2 to 1e-1 is drawn (its midpoint in log space is 10^-1.5).
  const cv::Point2d mid = 0.5 * (t.toPixel(2.0, 1e-2) + t.toPixel(3.0, 1e-1));
  const cv::Vec3b px =
      img.at<cv::Vec3b>(static_cast<int>(std::lround(mid.y)), static_cast<int>(std::lround(mid.x)));
  EXPECT_GT(px[0], 200);
  EXPECT_LT(px[2], 120);
}

// The maps of fig3 (trajectories), fig5 (zoom on one target) and an annotated frame (grid,
// estimates, insets, title, legend, scale bar in the order `nbv run` draws them).
TEST(Layout, MapTextBoxesDoNotOverlap) {
  {
    TextLayout layout;
    TopDownMap map(boundsOf(std::vector<Vec2>{{-1.0, 0.5}, {1.2, 2.0}, {0.1, -0.3}}, 0.25), 900,
                   700);
    map.drawTitle("Camera trajectories, trial 0");
    map.drawGrid();
    map.drawPath(std::vector<Vec2>{{0.1, -0.3}, {0.4, 0.2}, {0.5, 0.6}}, colors::kBlue);
    std::vector<LegendEntry> legend{{"supremum (kalman)", colors::kBlue},
                                    {"supremum (cells)", colors::kBlue, true, true},
                                    {"true target", colors::kBlack, false, false, Marker::Cross}};
    map.drawLegend(legend, map.emptiestCorner(legend));
    map.drawScaleBar();
    const auto boxes = layout.on(map.image());
    bool x_unit = false, y_unit = false;
    for (const auto& b : boxes) {
      x_unit |= b.text == "x [m]";
      y_unit |= b.text == "y [m]";
    }
    EXPECT_TRUE(x_unit) << "x axis name with its unit";
    EXPECT_TRUE(y_unit) << "y axis name with its unit";
    expectTidyLayout(boxes, "fig3 map");
  }
  {
    TextLayout layout;
    const Vec2 truth(0.30012, 1.00034);
    TopDownMap z(ellipseBounds(truth, Mat2::Identity() * 1e-8, 3.0).padded(0.1), 800, 800);
    z.drawTitle("supremum, kalman: target 2 of trial 0");
    z.drawGrid();
    for (int s = 0; s < 5; ++s)
      z.drawEstimate(truth + Vec2(1e-5 * s, -5e-6 * s), Mat2::Identity() * 1e-8 / (1 + s), 3.0,
                     colors::kBlack);
    std::vector<LegendEntry> legend{{"3-sigma every 750 obs.", colors::kBlack},
                                    {"set (cell intersection)", colors::kBlack, true, true},
                                    {"final estimate", colors::kRed},
                                    {"ground truth", colors::kBlue, false, false, Marker::Cross}};
    z.drawLegend(legend, z.emptiestCorner(legend));
    z.drawScaleBar();
    expectTidyLayout(layout.on(z.image()), "fig5 map");
  }
  {
    TextLayout layout;
    TopDownMap map(Bounds{-1.5, 1.5, -0.5, 2.5}, 700, 700);
    map.drawGrid();
    std::map<int, TargetEstimate> est;
    std::vector<TargetInset> insets;
    for (int id = 0; id < 3; ++id) {
      TargetEstimate e;
      e.mean = Vec2(-0.6 + 0.6 * id, 1.2);
      e.cov = Mat2::Identity() * 1e-8;
      est[id] = e;
      const Vec2& m = e.mean;
      insets.push_back({"tag " + std::to_string(id),
                        {m + Vec2(-2e-4, -1e-4), m + Vec2(2e-4, -1e-4), m + Vec2(0, 2e-4)},
                        m,
                        e.cov,
                        m + Vec2(5e-5, 0)});
    }
    map.drawEstimates(est, 3.0, colors::kRed, true);
    drawZoomInsets(map, insets, 3.0, colors::kPurple, colors::kRed);
    map.drawTitle("frame 12");
    map.drawLegend({{"trajectory", colors::kBlue},
                    {"3-sigma", colors::kRed},
                    {"set", colors::kPurple, true, true}});
    map.drawScaleBar();
    const auto boxes = layout.on(map.image());
    int inset_boxes = 0;
    for (const auto& b : boxes) inset_boxes += b.text.rfind("inset ", 0) == 0;
    EXPECT_EQ(inset_boxes, 3);
    expectTidyLayout(boxes, "annotated frame map");
  }
}

// Three tags side by side, closer than a label is wide: the label boxes are placed apart.
TEST(Layout, AnnotatedFrameLabelsDoNotOverlap) {
  cv::Mat gray(480, 640, CV_8UC1, cv::Scalar(128));
  std::vector<TagAnnotation> tags;
  for (int i = 0; i < 4; ++i) {
    TagAnnotation t;
    t.id = i;
    const double x = 200 + 45 * i, y = i == 3 ? 10 : 200;  // the last one at the top edge
    t.corners = {cv::Point2d(x, y + 30), cv::Point2d(x + 30, y + 30), cv::Point2d(x + 30, y),
                 cv::Point2d(x, y)};
    t.centre = {x + 15, y + 15};
    t.x_quantized = x - 319.5;
    t.accepted = i != 1;
    if (!t.accepted) t.note = "disparity out of range";
    tags.push_back(t);
  }
  TextLayout layout;
  const cv::Mat img = annotateImage(gray, tags);
  const auto boxes = layout.on(img);
  EXPECT_EQ(boxes.size(), 5u);  // one line per tag, two for the rejected one
  expectTidyLayout(boxes, "annotated image");
}

TEST(Layout, RecordsNothingWithoutALayoutAndRelocatesInsets) {
  cv::Mat a(50, 80, CV_8UC3, colors::kWhite);
  drawText(a, "free", {5, 20}, 0.5, colors::kBlack);  // no recorder: no-op
  TextLayout layout;
  EXPECT_TRUE(layout.on(a).empty());
  cv::Mat small(20, 30, CV_8UC3, colors::kWhite);
  drawText(small, "s", {2, 15}, 0.4, colors::kBlack);
  const cv::Rect before = layout.on(small).at(0).rect;
  small.copyTo(a(cv::Rect(40, 10, 30, 20)));
  relocateText(small, a, {40, 10});
  ASSERT_EQ(layout.on(a).size(), 1u);
  EXPECT_EQ(layout.on(a)[0].rect, before + cv::Point(40, 10));
  {
    const TextGroup group;
    drawText(a, "grouped", {5, 45}, 0.4, colors::kBlack);
  }
  EXPECT_EQ(layout.on(a).size(), 1u);
}

}  // namespace
}  // namespace nbv::viz
