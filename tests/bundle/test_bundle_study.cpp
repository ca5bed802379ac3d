// study --bundle end to end through the built binary, on one realistic scene x 60 frames, a
// gradient method and a baseline driven by the subpixel fusion: the bundle's tables and
// summary.json's "bundle" are written, with the four tags of each run estimated, every file the
// study writes without --bundle is the same byte for byte with it (the bundle only adds), and a
// merge reads the bundle's figures back from raw/bundle.csv.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "app/cli_fixture.hpp"

namespace nbv {
namespace {

namespace fs = std::filesystem;
using nbv::testing::csvRows;
using nbv::testing::readJson;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

TEST(BundleStudy, WritesTheBundleFiguresAndLeavesTheStudyAsItWas) {
  TempDir dir;
  const std::vector<std::string> base{
      "study",     "--steps",  "60",      "--scenes",  "1",         "--methods", "centroid,circle",
      "--fusions", "subpixel", "--world", "realistic", "--threads", "2",         "--quiet"};
  auto with = base, without = base;
  with.insert(with.end(), {"--bundle", "--out", dir / "with"});
  without.insert(without.end(), {"--out", dir / "without"});
  const auto a = runNbv(with, dir.path());
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto b = runNbv(without, dir.path());
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_NE(a.err.find("bundle @60f"), std::string::npos) << "the bundle's table on stderr";
  EXPECT_EQ(b.err.find("bundle"), std::string::npos) << b.err;

  // bundle.csv: a row per method at the one checkpoint (the last frame), the bundle's statistics
  // over the scene's 4 tags beside the fused ones.
  const auto t = csvRows(dir / "with/bundle.csv");
  ASSERT_EQ(t.size(), 3u);
  const auto& h = t[0];
  for (std::size_t i = 1; i < t.size(); ++i) {
    ASSERT_EQ(t[i].size(), h.size()) << i;
    EXPECT_EQ(t[i][column(h, "frame")], "60");
    EXPECT_EQ(t[i][column(h, "targets")], "4");
    const double e = std::stod(t[i][column(h, "mean_error_m")]);
    const double fused = std::stod(t[i][column(h, "fused_mean_error_m")]);
    EXPECT_GT(e, 0.0);
    EXPECT_LT(e, 0.05) << "errors in metres";
    EXPECT_GT(fused, 0.0);
    EXPECT_TRUE(std::isfinite(std::stod(t[i][column(h, "mean_nees")])));
    EXPECT_GT(std::stod(t[i][column(h, "mean_focal_sd")]), 0.0);
  }
  EXPECT_EQ(t[1][column(h, "method")], "centroid");
  EXPECT_EQ(t[2][column(h, "method")], "circle");
  const auto per = csvRows(dir / "with/bundle_per_scene.csv");
  ASSERT_EQ(per.size(), 3u);
  EXPECT_GT(std::stoi(per[1][column(per[0], "keyframes")]), 1);

  const auto s = readJson(dir / "with/summary.json");
  ASSERT_TRUE(s["parameters"].contains("bundle"));
  const auto& c = s["fusions"]["subpixel"]["centroid"]["bundle"];
  EXPECT_EQ(c["at_frames"]["60"]["targets"], 4);
  EXPECT_TRUE(c["mean_error_over_best_baseline"]["at_frames"]["60"].is_number());
  EXPECT_FALSE(
      s["fusions"]["subpixel"]["circle"]["bundle"].contains("mean_error_over_best_baseline"));

  // Off: no bundle file nor key; the study's own files are the same with and without it.
  EXPECT_FALSE(fs::exists(dir / "without/bundle.csv"));
  EXPECT_FALSE(fs::exists(dir / "without/bundle_per_scene.csv"));
  const auto s0 = readJson(dir / "without/summary.json");
  EXPECT_FALSE(s0["parameters"].contains("bundle"));
  EXPECT_FALSE(s0["fusions"]["subpixel"]["centroid"].contains("bundle"));
  for (const char* f : {"error_vs_frames.csv", "error_vs_distance.csv", "per_scene.csv",
                        "raw/frames.csv", "raw/runs.csv", "raw/scenes.csv", "raw/world.json"})
    EXPECT_TRUE(readText(dir / (std::string("with/") + f)) ==
                readText(dir / (std::string("without/") + f)))
        << f;
  // The summary, once the bundle's keys are taken out, too.
  auto s1 = s;
  s1["parameters"].erase("bundle");
  for (auto& [f, methods] : s1["fusions"].items())
    for (auto& [m, e] : methods.items()) e.erase("bundle");
  EXPECT_EQ(s1, s0);

  // The slice merged (alone) is what it was: the bundle's figures are read back from raw/.
  const auto m = runNbv({"study", "--merge", dir / "with", "--out", dir / "merged"}, dir.path());
  ASSERT_EQ(m.exit_code, 0) << m.err;
  for (const char* f : {"bundle.csv", "bundle_per_scene.csv", "summary.json", "raw/bundle.csv"})
    EXPECT_TRUE(readText(dir / (std::string("with/") + f)) ==
                readText(dir / (std::string("merged/") + f)))
        << f;
}

}  // namespace
}  // namespace nbv
