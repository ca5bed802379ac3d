// End-to-end tests of `nbv study` (the rendered study) on runs of a few frames: the merge of three
// one-scene slices, its refusals, bad options. The 2 scenes x 100 frames test of its outputs,
// merge and determinism is a long test: tests/study/test_rendered_study.cpp.
#include <nlohmann/json.hpp>

#include "app/cli_fixture.hpp"

using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

namespace {

nlohmann::json readJson(const std::string& path) {
  return nlohmann::json::parse(readText(path));
}

// Every file a study writes except timing.json (wall times).
const char* const kFiles[] = {
    "error_vs_frames.csv", "error_vs_distance.csv",   "per_scene.csv",
    "summary.json",        "fig_error_vs_frames.png", "fig_error_vs_distance.png",
    "raw/study.json",      "raw/scenes.csv",          "raw/runs.csv",
    "raw/frames.csv"};

}  // namespace

TEST(Study, MergesSlicesAndRefusesOverlapsGapsAndOtherParameters) {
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
  for (const char* f : kFiles)
    EXPECT_TRUE(readText(tmp / (std::string("all/") + f)) ==
                readText(tmp / (std::string("m/") + f)))
        << f;
}

TEST(Study, BadOptionsExitWithUsageErrors) {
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
      {"--fusions kalman --noise some.yaml", "--noise"},
  };
  for (const Case& c : cases) {
    const auto r = runNbv("study " + c.args + " --out " + tmp / "x", tmp);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
  }
}
