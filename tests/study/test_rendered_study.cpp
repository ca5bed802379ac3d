// The rendered study (`nbv study`) on 2 scenes x 100 frames, one gradient method and one baseline
// driven by the subpixel fusion: its outputs exist and parse, two one-scene slices merged are the
// two-scene run byte for byte, and so are runs with one and two loops at a time (determinism
// across --threads). About 400 closed-loop frames per run: a long test (ctest label "long"), run
// by the Release pass of CI; tests/app/test_study.cpp covers the same code on a few frames.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/cli_fixture.hpp"

using nbv::testing::csvRows;
using nbv::testing::isPng;
using nbv::testing::kStudyFiles;
using nbv::testing::readJson;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

namespace {

std::size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

const std::string kSmall = "study --steps 100 --methods centroid,circle --fusions subpixel ";

}  // namespace

TEST(RenderedStudy, OutputsMergeAndDeterminism) {
  TempDir tmp;
  const auto whole =
      runNbv(kSmall + "--first-scene 1 --scenes 2 --threads 2 --out " + tmp / "whole", tmp);
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  EXPECT_NE(whole.err.find("runs"), std::string::npos) << "a progress line on stderr";
  for (const char* f : kStudyFiles)
    EXPECT_TRUE(std::filesystem::exists(tmp / (std::string("whole/") + f))) << f;
  EXPECT_TRUE(isPng(tmp / "whole/fig_error_vs_frames.png"));
  EXPECT_TRUE(isPng(tmp / "whole/fig_error_vs_distance.png"));

  // error_vs_frames.csv: every frame of every (method, fusion), over both scenes' 4 targets.
  const auto frames = csvRows(tmp / "whole/error_vs_frames.csv");
  ASSERT_EQ(frames.size(), 1u + 2 * 100);
  const auto& fh = frames[0];
  EXPECT_EQ(fh[0], "method");
  const std::size_t c_frame = column(fh, "frame"), c_mean = column(fh, "mean_error_m"),
                    c_med = column(fh, "median_error_m"), c_q1 = column(fh, "q1_error_m"),
                    c_q3 = column(fh, "q3_error_m"), c_targets = column(fh, "targets");
  for (std::size_t i = 1; i < frames.size(); ++i) {
    const auto& r = frames[i];
    ASSERT_EQ(r.size(), fh.size()) << i;
    EXPECT_EQ(std::stoi(r[c_frame]), static_cast<int>((i - 1) % 100 + 1));
    if (std::stoi(r[c_frame]) == 100) {
      EXPECT_EQ(r[c_targets], "8") << "every tag of both scenes estimated by the end";
      const double q1 = std::stod(r[c_q1]), med = std::stod(r[c_med]), q3 = std::stod(r[c_q3]);
      EXPECT_LE(q1, med);
      EXPECT_LE(med, q3);
      EXPECT_GT(std::stod(r[c_mean]), 0.0);
      EXPECT_LT(std::stod(r[c_mean]), 0.05) << "errors in metres, centimetre-level at worst";
    }
  }
  // per_scene.csv: a row per scene, fusion and method; the baseline travels as far as the
  // gradient method of its scene and fusion.
  const auto per = csvRows(tmp / "whole/per_scene.csv");
  ASSERT_EQ(per.size(), 1u + 2 * 2);
  const std::size_t c_dist = column(per[0], "distance_m"), c_method = column(per[0], "method");
  for (std::size_t i = 1; i < per.size(); i += 2) {
    ASSERT_EQ(per[i][c_method], "centroid");
    ASSERT_EQ(per[i + 1][c_method], "circle");
    const double g = std::stod(per[i][c_dist]), b = std::stod(per[i + 1][c_dist]);
    EXPECT_GT(g, 0.0);
    EXPECT_NEAR(b, g, 1e-3 * g) << "row " << i;
  }
  const auto j = readJson(tmp / "whole/summary.json");
  EXPECT_EQ(j["scenes_run"], 2);
  EXPECT_EQ(j["parameters"]["first_scene"], 1);
  for (const char* f : {"subpixel"})
    for (const char* m : {"centroid", "circle"}) {
      const auto& e = j["fusions"][f][m];
      ASSERT_TRUE(e["at_frames"].contains("100")) << f << " " << m;
      EXPECT_EQ(e["at_frames"]["100"]["targets"], 8);
      EXPECT_TRUE(e["at_frames"]["100"]["mean_nees"].is_number());
      const double inside = e["at_frames"]["100"]["frac_inside_95"];
      EXPECT_GE(inside, 0.0);
      EXPECT_LE(inside, 1.0);
      EXPECT_TRUE(e["at_distance_m"].contains("0.01"));
    }
  EXPECT_TRUE(
      j["fusions"]["subpixel"]["centroid"]["mean_error_over_best_baseline"]["at_frames"]["100"]
          .is_number());

  // Two one-scene slices, one loop at a time, merged: byte for byte the two-scene run.
  ASSERT_EQ(
      runNbv(kSmall + "--first-scene 2 --scenes 1 --threads 1 --quiet --out " + tmp / "b", tmp)
          .exit_code,
      0);
  ASSERT_EQ(
      runNbv(kSmall + "--first-scene 1 --scenes 1 --threads 1 --quiet --out " + tmp / "a", tmp)
          .exit_code,
      0);
  const auto m =
      runNbv("study --merge " + tmp / "b" + " " + tmp / "a" + " --out " + tmp / "m", tmp);
  ASSERT_EQ(m.exit_code, 0) << m.err;
  for (const char* f : kStudyFiles)
    EXPECT_TRUE(readText(tmp / (std::string("whole/") + f)) ==
                readText(tmp / (std::string("m/") + f)))
        << f;
}
