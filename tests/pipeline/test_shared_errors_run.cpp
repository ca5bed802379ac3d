// The loop in a world with calibration errors (lib/doc/fusions.md, "Shared errors"): every fusion
// considers the world's stated deviations, so its covariance is honest. The world seeds here
// (11, 12, 13) are not the ones the constants were looked at on (1..5, lib/doc/fusions.md):
// the NEES of kalman and subpixel stays in the chi-square(2) band over the scenes, at least 90 % of
// the tags lie inside their 95 % ellipse, and the cells hold the truth. Without the shared
// errors the same runs are far outside (the control: the test fails if they are not considered).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

using namespace nbv;
using nbv::test::readText;
using nbv::test::TempDir;

namespace {

nlohmann::json runCalibrationWorld(const std::string& out, std::uint64_t seed, bool consider) {
  std::string why;
  auto scene = loadScene(nbv::test::defaultScenePath(), &why);
  EXPECT_TRUE(scene.has_value()) << why;
  RunOptions opt;
  if (scene) opt.scene = *scene;
  opt.steps = 150;
  opt.session.out_dir = out;
  opt.world = World::ideal();
  opt.world.name = "calibration";
  opt.world.seed = seed;
  opt.world.calibration = World::realistic().calibration;
  if (!consider) {
    // A caller's shared errors win over the world's: a negligible one stands for "none".
    opt.session.shared.calibration.baseline_rel = 1e-12;
    opt.session.shared_source = "test: none";
  }
  RunStats st;
  EXPECT_TRUE(runClosedLoop(opt, nullptr, nullptr, &st, &why)) << why;
  return nlohmann::json::parse(readText(out + "/summary.json"));
}

}  // namespace

TEST(SharedErrorsRun, CalibrationWorldNeesInBandAndCellsHoldTheTruth) {
  TempDir tmp("nbv_shared_run");
  double nees_sum[2] = {0, 0};
  int tags = 0, inside[2] = {0, 0}, held = 0, sets = 0, control_outside = 0;
  const char* names[2] = {"subpixel", "kalman"};
  for (std::uint64_t seed : {11u, 12u, 13u}) {
    const auto s = runCalibrationWorld(tmp / ("s" + std::to_string(seed)), seed, true);
    ASSERT_TRUE(s.contains("shared_errors"));
    EXPECT_EQ(s["shared_errors"]["source"], "world calibration");
    for (const auto& [id, t] : s["targets"].items()) {
      ++tags;
      for (int f = 0; f < 2; ++f) {
        const auto& v = t["fusions"][names[f]]["nees"];
        ASSERT_FALSE(v.is_null()) << id;
        nees_sum[f] += v.get<double>();
        inside[f] += v.get<double>() <= kNees95 ? 1 : 0;
      }
      ++sets;
      held += t["fusions"]["cells"]["contains_truth"].get<bool>() ? 1 : 0;
    }
    const auto c = runCalibrationWorld(tmp / ("c" + std::to_string(seed)), seed, false);
    for (const auto& [id, t] : c["targets"].items())
      control_outside += t["fusions"]["subpixel"]["nees"].get<double>() > kNees95 ? 1 : 0;
  }
  ASSERT_GT(tags, 0);
  for (int f = 0; f < 2; ++f) {
    // The band: a mean of 2 for a consistent estimate; one draw per scene shared by its tags, so
    // three scenes leave a wide spread: [0.2, 6].
    EXPECT_GT(nees_sum[f] / tags, 0.2) << names[f];
    EXPECT_LT(nees_sum[f] / tags, 6.0) << names[f];
    EXPECT_GE(inside[f], 0.9 * tags) << names[f];
  }
  EXPECT_EQ(held, sets);
  EXPECT_GE(control_outside, tags / 2);  // without the shared errors most tags are outside
}
