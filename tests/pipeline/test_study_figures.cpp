// The figures of `nbv simulate`: every text box of every figure lies in its image and meets no
// other, and Fig. 4 draws each curve only as far as all trials reached.
#include <filesystem>
#include <map>

#include "app/cli_fixture.hpp"
#include "nbv/study/point_study.hpp"
#include "nbv/study/point_study_report.hpp"
#include "nbv/viz/draw.hpp"
#include "viz/layout_check.hpp"

using namespace nbv;
using nbv::testing::TempDir;

namespace {

TEST(StudyFigures, EveryFigureHasNonOverlappingTextInsideTheImage) {
  StudyOptions o;
  o.trials = 2;
  o.iterations = 400;
  o.snapshot_every = 100;
  o.threads = 1;
  const std::vector<TrialResult> results = runStudy(o);
  ASSERT_EQ(results.size(), 2u);
  TempDir tmp;
  viz::TextLayout layout;
  std::string why;
  ASSERT_TRUE(writeStudy(tmp.path().string(), o, results, 0.0, &why)) << why;
  std::map<std::string, std::vector<viz::TextBox>> by_file;
  for (const viz::TextBox& b : layout.boxes())
    if (!b.file.empty()) by_file[std::filesystem::path(b.file).filename().string()].push_back(b);
  for (const char* f : {"fig3_trajectories.png", "fig4_error_vs_distance.png", "fig5_ellipses.png",
                        "fig5_cells.png"}) {
    ASSERT_TRUE(by_file.count(f)) << f << " recorded no text";
    EXPECT_GE(by_file[f].size(), 5u) << f;
    viz::expectTidyLayout(by_file[f], f);
  }
}

TEST(StudyFigures, Fig4ShowsEveryDistanceReachedAndTheTrialsEachPointAverages) {
  StudyOptions o;
  o.methods = {Method::Supremum, Method::Straight};
  o.fusions = {Fusion::Kalman, Fusion::Cells};
  std::vector<MethodCurve> curves(2);
  curves[0].method = Method::Supremum;  // all 3 trials reach 15 cm and beyond
  curves[0].mean_error.assign(200, 1e-3);
  curves[0].trials.assign(200, 3);
  curves[1].method = Method::Straight;  // one trial stops at 121 mm, another at 130 mm
  curves[1].fusion = Fusion::Cells;
  curves[1].mean_error.assign(140, 2e-5);
  curves[1].trials.assign(140, 3);
  for (std::size_t j = 122; j < 140; ++j) curves[1].trials[j] = j < 131 ? 2 : 1;
  const auto series = fig4Series(curves, o, 3, false);
  ASSERT_EQ(series.size(), 2u);
  EXPECT_EQ(series[0].x.size(), 151u);  // 0 .. 150 mm
  EXPECT_NEAR(series[0].x.back(), 0.150, 1e-12);
  EXPECT_FALSE(series[0].dashed);
  ASSERT_EQ(series[1].x.size(), 140u);  // 0 .. 139 mm: as far as the last trial went
  EXPECT_NEAR(series[1].x.back(), 0.139, 1e-12);
  EXPECT_TRUE(series[1].dashed);
  EXPECT_EQ(series[1].name, "straight (cells)");
  // The panel below: the share of the trials averaged, stepping where the trials stop.
  const auto share = fig4Series(curves, o, 3, true);
  ASSERT_EQ(share.size(), 2u);
  ASSERT_EQ(share[1].y.size(), 140u);
  EXPECT_DOUBLE_EQ(share[1].y[121], 100.0);
  EXPECT_NEAR(share[1].y[122], 200.0 / 3.0, 1e-9);
  EXPECT_NEAR(share[1].y[131], 100.0 / 3.0, 1e-9);
  for (double y : share[0].y) EXPECT_DOUBLE_EQ(y, 100.0);

  // Drawn: no pixel of the curve's colour right of where its last trial stopped.
  viz::Series s = series[1];
  s.color = cv::Scalar(255, 0, 0);
  viz::PlotOptions po;
  po.x_scale = 100;
  po.x_min = 0;
  po.x_max = 15;
  po.log_y = true;
  po.legend = false;
  viz::PlotTransform t;
  const cv::Mat img = viz::linePlot({s}, po, &t);
  const int end_u = static_cast<int>(std::ceil(t.toPixel(0.139, 2e-5).x)) + s.thickness + 1;
  int beyond = 0, before = 0;
  for (int v = t.area.y; v < t.area.y + t.area.height; ++v)
    for (int u = t.area.x; u < t.area.x + t.area.width; ++u) {
      const cv::Vec3b px = img.at<cv::Vec3b>(v, u);
      if (px[0] > 200 && px[1] < 80 && px[2] < 80) (u > end_u ? beyond : before)++;
    }
  EXPECT_GT(before, 100);
  EXPECT_EQ(beyond, 0);

  // A real study: every point averages the trials that got there, and the panel says how many.
  StudyOptions small;
  small.trials = 2;
  small.iterations = 300;
  small.threads = 1;
  const auto results = runStudy(small);
  const auto real = aggregate(results, small);
  const auto rs = fig4Series(real, small, results.size(), false);
  const auto rt = fig4Series(real, small, results.size(), true);
  ASSERT_EQ(rs.size(), real.size());
  for (std::size_t c = 0; c < real.size(); ++c) {
    ASSERT_FALSE(rs[c].x.empty());
    ASSERT_EQ(rt[c].x.size(), rs[c].x.size());
    for (std::size_t j = 0; j < rs[c].x.size(); ++j) {
      EXPECT_GE(real[c].trials[j], 1);
      EXPECT_DOUBLE_EQ(rs[c].y[j], real[c].mean_error[j]);
      EXPECT_DOUBLE_EQ(rt[c].y[j], 50.0 * real[c].trials[j]);
    }
  }
}

}  // namespace
