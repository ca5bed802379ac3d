// End-to-end tests of `nbv study` (the rendered study) on runs of a few frames: the merge of three
// one-scene slices, its refusals, bad options. The 2 scenes x 100 frames test of its outputs,
// merge and determinism is a long test: tests/study/test_rendered_study.cpp.
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/cli_fixture.hpp"

using nbv::testing::csvRows;
using nbv::testing::kStudyFiles;
using nbv::testing::readJson;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

namespace {

/// p-quantile of sorted values, interpolated linearly between order statistics.
double quantile(const std::vector<double>& v, double p) {
  const double h = p * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

TEST(StudyCommand, CurvesAreTheStatisticsOfTheRawErrors) {
  TempDir tmp;
  ASSERT_EQ(runNbv("study --methods centroid,straight --fusions kalman --scenes 2 --steps 4 "
                   "--quiet --out " +
                       tmp / "s",
                   tmp)
                .exit_code,
            0);
  // The targets' errors and NEES of each (method, frame) over both scenes, from raw/frames.csv.
  std::map<std::pair<std::string, int>, std::pair<std::vector<double>, std::vector<double>>> raw;
  const auto frames = csvRows(tmp / "s/raw/frames.csv");
  ASSERT_EQ(frames[0].size(), 8u + 2 * 4);
  for (std::size_t i = 1; i < frames.size(); ++i) {
    auto& [err, nees] = raw[{frames[i][1], std::stoi(frames[i][3]) + 1}];
    for (std::size_t t = 0; t < 4; ++t) {
      if (!frames[i][8 + 2 * t].empty()) err.push_back(std::stod(frames[i][8 + 2 * t]));
      if (!frames[i][9 + 2 * t].empty()) nees.push_back(std::stod(frames[i][9 + 2 * t]));
    }
  }
  ASSERT_EQ(raw.size(), 2u * 4);
  const auto curve = csvRows(tmp / "s/error_vs_frames.csv");
  ASSERT_EQ(curve.size(), 1u + 2 * 4);
  for (std::size_t i = 1; i < curve.size(); ++i) {
    const auto& r = curve[i];
    auto [err, nees] = raw.at({r[0], std::stoi(r[2])});
    ASSERT_FALSE(err.empty());
    std::sort(err.begin(), err.end());
    double sum = 0, nsum = 0;
    for (double e : err) sum += e;
    for (double q : nees) nsum += q;
    const double inside = static_cast<double>(std::count_if(nees.begin(), nees.end(),
                                                            [](double q) { return q <= 5.991; })) /
                          static_cast<double>(nees.size());
    EXPECT_EQ(std::stoi(r[4]), static_cast<int>(err.size()));
    const double tol = 1e-12;
    EXPECT_NEAR(std::stod(r[5]), sum / static_cast<double>(err.size()), tol) << i;
    EXPECT_NEAR(std::stod(r[6]), quantile(err, 0.5), tol) << i;
    EXPECT_NEAR(std::stod(r[7]), quantile(err, 0.25), tol) << i;
    EXPECT_NEAR(std::stod(r[8]), quantile(err, 0.75), tol) << i;
    EXPECT_NEAR(std::stod(r[9]), nsum / static_cast<double>(nees.size()), 1e-9) << i;
    EXPECT_NEAR(std::stod(r[10]), inside, 1e-12) << i;
  }
}

TEST(StudyCommand, MergesSlicesAndRefusesOverlapsGapsAndOtherParameters) {
  TempDir tmp;
  const std::string tiny = "study --methods centroid,circle --fusions cells --quiet ";
  for (const auto& [name, args] : std::vector<std::pair<std::string, std::string>>{
           {"s1", "--first-scene 1 --scenes 1 --steps 3 --threads 1"},
           {"s3", "--first-scene 3 --scenes 1 --steps 3 --threads 1"},
           {"s2", "--first-scene 2 --scenes 1 --steps 3 --threads 1"},
           {"s2steps", "--first-scene 2 --scenes 1 --steps 4 --threads 1"},
           {"all", "--first-scene 1 --scenes 3 --steps 3 --threads 2"}})
    ASSERT_EQ(runNbv(tiny + args + " --out " + tmp / name, tmp).exit_code, 0) << name;
  auto r = runNbv("study --merge " + tmp / "s1" + " " + tmp / "s1" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("scene 1 is also in"), std::string::npos) << r.err;
  r = runNbv("study --merge " + tmp / "s1" + " " + tmp / "s3" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("gap"), std::string::npos) << r.err;
  r = runNbv("study --merge " + tmp / "s1" + " " + tmp / "s2steps" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("parameters differ"), std::string::npos) << r.err;
  r = runNbv("study --merge " + tmp / "nothing-here" + " --out " + tmp / "m", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--merge takes the --out folders of nbv study"), std::string::npos) << r.err;
  r = runNbv(
      "study --merge " + tmp / "s1" + " " + tmp / "s2" + " " + tmp / "s3" + " --out " + tmp / "m",
      tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readJson(tmp / "m/summary.json")["scenes_run"], 3);
  // The slices (one loop at a time) merged are the three-scene run (two loops at a time).
  for (const char* f : kStudyFiles)
    EXPECT_TRUE(readText(tmp / (std::string("all/") + f)) ==
                readText(tmp / (std::string("m/") + f)))
        << f;
}

TEST(StudyCommand, BadOptionsExitWithUsageErrors) {
  TempDir tmp;
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--scenes 0", "--scenes"},
      {"--steps 0", "--steps"},
      {"--first-scene -1", "--first-scene"},
      {"--methods supremum,bogus", "bogus"},
      {"--fusions kalman,particles", "particles"},
      {"--pixels half", "--pixels"},
      {"--threads -2", "--threads"},
      {"--targets 0", "--targets"},
      {"--tag-size -1", "--tag-size"},
      {"--fusions kalman --pixels integer --noise some.yaml", "--noise"},  // unused: 2
  };
  for (const Case& c : cases) {
    const auto r = runNbv("study " + c.args + " --out " + tmp / "x", tmp);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
  }
}
