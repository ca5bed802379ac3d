// nbv run's windowed rendering (lib/doc/performance.md): the loop renders only the windows the tag
// tracker reads, and its outputs are those of a run rendering whole frames, byte for byte.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/temp_dir.hpp"

using namespace nbv;
using nbv::test::readText;
using nbv::test::TempDir;

namespace {

RunOptions defaultRun(const std::string& out_dir, int steps) {
  std::string why;
  auto scene = loadScene(nbv::test::defaultScenePath(), &why);
  EXPECT_TRUE(scene.has_value()) << why;
  RunOptions opt;
  if (scene) opt.scene = *scene;
  opt.steps = steps;
  opt.session.out_dir = out_dir;
  return opt;
}

RunStats run(const RunOptions& opt) {
  RunStats st;
  std::string why;
  EXPECT_TRUE(runClosedLoop(opt, nullptr, nullptr, &st, &why)) << why;
  return st;
}

}  // namespace

// 150 frames of the default scene, windowed and whole: the same observations.csv and
// trajectory.csv, byte for byte; the windowed run rendered windows most of the time, the whole
// run never did, and both made the same detector calls.
TEST(WindowRun, ShortRunGivesTheSameOutputsAsWholeFrames) {
  TempDir tmp;
  RunOptions windows = defaultRun(tmp / "windows", 150), whole = defaultRun(tmp / "whole", 150);
  whole.window_render = false;
  const RunStats w = run(windows), f = run(whole);
  ASSERT_EQ(w.frames, 150);
  ASSERT_EQ(f.frames, 150);
  EXPECT_EQ(f.window_renders, 0);
  EXPECT_EQ(f.full_renders, 2 * 150);
  EXPECT_GT(w.window_renders, 2 * 150 * 3 / 4);
  EXPECT_LT(w.full_renders, 2 * 150 / 4);
  const std::string obs = readText(tmp / "windows/observations.csv");
  EXPECT_GT(obs.size(), 1000u);
  EXPECT_EQ(obs, readText(tmp / "whole/observations.csv"));
  EXPECT_EQ(readText(tmp / "windows/trajectory.csv"), readText(tmp / "whole/trajectory.csv"));
  const auto sw = nlohmann::json::parse(readText(tmp / "windows/summary.json"));
  const auto sf = nlohmann::json::parse(readText(tmp / "whole/summary.json"));
  EXPECT_EQ(sw["detections"], sf["detections"]);
  EXPECT_EQ(sw["renders"]["windows"], w.window_renders);
}

// When the images are an output (a recording, dumped frames), every frame is rendered whole.
TEST(WindowRun, ImagesThatAreOutputsAreRenderedWhole) {
  TempDir tmp;
  RunOptions rec = defaultRun(tmp / "rec", 20);
  rec.record_dir = tmp / "sequence";
  RunStats st = run(rec);
  EXPECT_EQ(st.window_renders, 0);
  EXPECT_EQ(st.full_renders, 2 * 20);
  RunOptions dump = defaultRun(tmp / "dump", 20);
  dump.session.dump_every = 10;
  st = run(dump);
  EXPECT_EQ(st.window_renders, 0);
  EXPECT_EQ(st.full_renders, 2 * 20);
}
