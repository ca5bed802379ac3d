// The paper's Fig. 4 on the closed loop with the paper's filter (--fusion kalman, rho 1e-5): on
// the default rendered scene, the supremum and centroid objectives localize the tags better than
// the circle and straight baselines after 250 and 500 frames (2.5 and 5 cm of travel). Four
// 500-frame runs: a long test (ctest label "long"), run in the Release pass of CI. (With the
// cells driving the planner this claim does not hold on the rendered loop: see lib/doc/results.md.)
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "nbv/io/observation_log.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;

namespace {

/// Mean over tags of |estimate - truth| after each frame, from observations.csv.
std::map<int, double> errorPerFrame(const std::string& log) {
  std::string why;
  const auto rows = readObservationLog(log, &why);
  EXPECT_TRUE(rows) << why;
  std::map<int, std::pair<double, int>> acc;
  for (const ObservationRow& r : *rows) {
    if (!r.estimate) continue;  // no estimate of this tag yet
    auto& a = acc[r.frame];
    a.first += (*r.estimate - *r.truth).norm();
    ++a.second;
  }
  std::map<int, double> out;
  for (const auto& [f, a] : acc) out[f] = a.first / a.second;
  return out;
}

}  // namespace

TEST(LoopObjectives, GradientObjectivesBeatTheBaselinesEarly) {
  std::string why;
  const auto scene = loadScene(nbv::test::defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  const auto dir = std::filesystem::temp_directory_path() /
                   ("nbv-loop-objectives-" + std::to_string(::getpid()));
  std::map<Method, std::map<int, double>> err;
  for (Method m : {Method::Supremum, Method::Centroid, Method::Circle, Method::Straight}) {
    RunOptions opt;
    opt.scene = *scene;
    opt.steps = 500;
    opt.session.method = m;
    opt.session.fusion = Fusion::Kalman;
    opt.session.planner.flow.rho = kPaperRho;
    opt.session.out_dir = (dir / toString(m)).string();
    RunStats stats;
    ASSERT_TRUE(runClosedLoop(opt, {}, nullptr, &stats, &why)) << why;
    ASSERT_EQ(stats.frames, 500);
    err[m] = errorPerFrame(opt.session.out_dir + "/observations.csv");
  }
  std::filesystem::remove_all(dir);
  for (int frame : {249, 499}) {
    const double baseline =
        std::min(err[Method::Circle].at(frame), err[Method::Straight].at(frame));
    for (Method m : {Method::Supremum, Method::Centroid}) {
      // "Clearly lower": at least a fifth below the better baseline.
      EXPECT_LT(err[m].at(frame), 0.8 * baseline)
          << toString(m) << " at frame " << frame << ": " << err[m].at(frame) << " m against "
          << baseline << " m";
    }
  }
}
