// The loop in a world with error sources (lib/doc/world.md): the ideal world is today's loop byte
// for byte; each error source, applied alone, changes what it should (a test that fails when a
// source's perturbation is not applied); a realistic run is deterministic, renders windows as it
// renders whole frames, and records its world in summary.json and world_trajectory.csv; run and
// study take --world and refuse a bad one.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "nbv/io/csv.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

using namespace nbv;
using nbv::test::readText;
using nbv::test::runNbv;
using nbv::test::TempDir;
namespace fs = std::filesystem;

namespace {

RunOptions defaultRun(const std::string& out_dir, int steps, const World& world = World{}) {
  std::string why;
  auto scene = loadScene(nbv::test::defaultScenePath(), &why);
  EXPECT_TRUE(scene.has_value()) << why;
  RunOptions opt;
  if (scene) opt.scene = *scene;
  opt.steps = steps;
  opt.session.out_dir = out_dir;
  opt.world = world;
  return opt;
}

void run(const RunOptions& opt) {
  RunStats st;
  std::string why;
  ASSERT_TRUE(runClosedLoop(opt, nullptr, nullptr, &st, &why)) << why;
  ASSERT_EQ(st.frames, opt.steps);
}

/// summary.json without its wall times.
nlohmann::json summaryWithoutTimes(const std::string& dir) {
  auto j = nlohmann::json::parse(readText(dir + "/summary.json"));
  for (const char* k : {"wall_seconds", "frames_per_second", "seconds"}) j.erase(k);
  return j;
}

/// A world with one source of the realistic preset.
World only(const std::string& source) {
  const World r = World::realistic();
  World w = World::ideal();
  w.name = source;
  w.seed = r.seed;
  if (source == "calibration") w.calibration = r.calibration;
  if (source == "odometry") w.odometry = r.odometry;
  if (source == "sensor") w.sensor = r.sensor;
  return w;
}

}  // namespace

// An explicit ideal world is the default loop, file for file, and writes nothing more.
TEST(WorldRun, TheIdealWorldIsTodaysLoop) {
  TempDir tmp;
  run(defaultRun(tmp / "default", 60));
  run(defaultRun(tmp / "ideal", 60, World::ideal()));
  for (const char* f : {"observations.csv", "trajectory.csv"})
    EXPECT_EQ(readText(tmp / "default/" + f), readText(tmp / "ideal/" + f)) << f;
  EXPECT_EQ(summaryWithoutTimes(tmp / "default"), summaryWithoutTimes(tmp / "ideal"));
  EXPECT_FALSE(summaryWithoutTimes(tmp / "ideal").contains("world"));
  EXPECT_FALSE(fs::exists(tmp / "ideal/world_trajectory.csv"));
}

// Each source alone changes the observations (its perturbation is applied); the calibration and
// the sensor leave the motion exact, the odometry makes the true path differ from the odometry's.
TEST(WorldRun, EachSourceChangesWhatItShould) {
  TempDir tmp;
  run(defaultRun(tmp / "ideal", 25));
  const std::string ideal_obs = readText(tmp / "ideal/observations.csv");
  for (const char* source : {"calibration", "odometry", "sensor"}) {
    const std::string dir = tmp / source;
    run(defaultRun(dir, 25, only(source)));
    EXPECT_NE(readText(dir + "/observations.csv"), ideal_obs) << source;
    const auto rows = csv::Reader::open(dir + "/world_trajectory.csv", nullptr);
    ASSERT_TRUE(rows) << source;
    csv::Row row;
    ASSERT_TRUE(rows->next(&row));  // header
    double most = 0;
    int n = 0;
    while (rows->next(&row)) {
      ++n;
      const double dx = std::stod(row.fields[1]) - std::stod(row.fields[4]);
      const double dy = std::stod(row.fields[2]) - std::stod(row.fields[5]);
      most = std::max(most, std::hypot(dx, dy));
    }
    EXPECT_EQ(n, 25) << source;
    if (std::string(source) == "odometry")
      EXPECT_GT(most, 0.0) << source;
    else
      EXPECT_EQ(most, 0.0) << source;
    const auto s = summaryWithoutTimes(dir);
    EXPECT_EQ(s["world"]["name"], source);
  }
  // The calibration's draw: the renderers' rig is not the estimator's.
  const auto s = summaryWithoutTimes(tmp / "calibration");
  EXPECT_NE(s["world"]["realization"]["true_rig"]["baseline_m"],
            s["world"]["realization"]["believed_rig"]["baseline_m"]);
}

// A realistic run: the same outputs twice, and windowed as with whole frames.
TEST(WorldRun, RealisticRunsAreDeterministicAndWindowsAreWholeFrames) {
  TempDir tmp;
  run(defaultRun(tmp / "a", 25, World::realistic()));
  run(defaultRun(tmp / "b", 25, World::realistic()));
  RunOptions whole = defaultRun(tmp / "whole", 25, World::realistic());
  whole.window_render = false;
  run(whole);
  for (const char* f : {"observations.csv", "trajectory.csv", "world_trajectory.csv"}) {
    const std::string a = readText(tmp / "a/" + f);
    EXPECT_FALSE(a.empty()) << f;
    EXPECT_EQ(a, readText(tmp / "b/" + f)) << f;
    EXPECT_EQ(a, readText(tmp / "whole/" + f)) << f;
  }
  const auto sa = summaryWithoutTimes(tmp / "a"), sw = summaryWithoutTimes(tmp / "whole");
  EXPECT_GT(sa["renders"]["windows"].get<int>(), 0);
  EXPECT_EQ(sw["renders"]["windows"].get<int>(), 0);
  EXPECT_EQ(sa["detections"], sw["detections"]);
  // Another scene seed, another draw.
  RunOptions other = defaultRun(tmp / "other", 25, World::realistic());
  other.world_scene_seed = 1;
  run(other);
  EXPECT_NE(readText(tmp / "other/observations.csv"), readText(tmp / "a/observations.csv"));
}

// The command line: --world ideal is the default run byte for byte; --world realistic records the
// world; a bad world is a usage error naming --world and the problem.
TEST(WorldRun, RunAndStudyTakeWorld) {
  TempDir tmp;
  ASSERT_EQ(runNbv("run --steps 20 --quiet --out " + tmp / "plain", tmp).exit_code, 0);
  ASSERT_EQ(runNbv("run --steps 20 --quiet --world ideal --out " + tmp / "ideal", tmp).exit_code,
            0);
  EXPECT_EQ(readText(tmp / "plain/observations.csv"), readText(tmp / "ideal/observations.csv"));
  EXPECT_EQ(readText(tmp / "plain/trajectory.csv"), readText(tmp / "ideal/trajectory.csv"));
  EXPECT_EQ(summaryWithoutTimes(tmp / "plain"), summaryWithoutTimes(tmp / "ideal"));
  auto r = runNbv("run --steps 20 --quiet --world realistic --out " + tmp / "real", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = summaryWithoutTimes(tmp / "real");
  EXPECT_EQ(s["world"]["name"], "realistic");
  EXPECT_EQ(s["world"]["seed"], 1);
  EXPECT_EQ(s["world"]["calibration"]["principal_point_sd_px"], 0.3);
  EXPECT_TRUE(s["world"]["realization"]["true_rig"].contains("vertical_misalignment_px"));
  EXPECT_TRUE(fs::exists(tmp / "real/world_trajectory.csv"));
  // --force clears a realistic run's world_trajectory.csv with the rest.
  r = runNbv("run --steps 2 --quiet --force --out " + tmp / "real", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "real/world_trajectory.csv"));

  r = runNbv("run --steps 2 --world perfect --out " + tmp / "bad", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--world: perfect"), std::string::npos) << r.err;
  nbv::test::writeText(tmp / "w.yaml",
                       "name: w\nbase: realistic\nsensor: {read_noise_sd_dn: -1}\n");
  r = runNbv("run --steps 2 --world " + tmp / "w.yaml" + " --out " + tmp / "bad2", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("sensor.read_noise_sd_dn"), std::string::npos) << r.err;

  // The study: the world in its parameters and each scene's draw in raw/world.json; none of it
  // for the ideal world.
  const std::string tiny =
      "study --methods centroid --fusions kalman --scenes 2 --steps 3 --quiet ";
  ASSERT_EQ(runNbv(tiny + "--out " + tmp / "s_ideal", tmp).exit_code, 0);
  EXPECT_FALSE(fs::exists(tmp / "s_ideal/raw/world.json"));
  EXPECT_FALSE(
      nlohmann::json::parse(readText(tmp / "s_ideal/raw/study.json")).contains("error_world"));
  r = runNbv(tiny + "--world realistic --out " + tmp / "s_real", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto study = nlohmann::json::parse(readText(tmp / "s_real/raw/study.json"));
  EXPECT_EQ(study["error_world"]["name"], "realistic");
  const auto draws = nlohmann::json::parse(readText(tmp / "s_real/raw/world.json"));
  ASSERT_EQ(draws["scenes"].size(), 2u);
  EXPECT_EQ(draws["scenes"][0]["scene"], 1);
  EXPECT_NE(draws["scenes"][0]["draw"]["true_rig"]["baseline_m"],
            draws["scenes"][1]["draw"]["true_rig"]["baseline_m"]);
  EXPECT_NE(readText(tmp / "s_real/raw/frames.csv"), readText(tmp / "s_ideal/raw/frames.csv"));
  r = runNbv(tiny + "--world nowhere.yaml --out " + tmp / "s_bad", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--world"), std::string::npos) << r.err;
}

// A realistic run's recording (its images through the world, the odometry poses, the believed rig
// with the calibration's deviations, the odometry's drift deviations) replays to the run's
// detected columns, estimates and covariances.
TEST(WorldRun, ARealisticRecordingReplaysToTheRunsEstimates) {
  TempDir tmp;
  auto r = runNbv(
      "run --steps 20 --quiet --world realistic --record " + tmp / "seq" + " --out " + tmp / "run",
      tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("replay " + tmp / "seq" + " --quiet --out " + tmp / "replay", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto columns = [](const std::string& path) {
    std::vector<std::vector<std::string>> out;
    auto rd = csv::Reader::open(path, nullptr);
    EXPECT_TRUE(rd) << path;
    if (!rd) return out;
    csv::Row row;
    std::vector<std::size_t> at;
    if (rd->next(&row))
      // The covariance too: the recording carries what the run considered (rig.yaml's
      // calibration_sd, odometry.yaml), and the replay considers exactly that.
      for (const char* c :
           {"frame", "tag_id", "u_left", "u_right", "est_x", "est_y", "cov_xx", "cov_xy", "cov_yy"})
        at.push_back(std::find(row.fields.begin(), row.fields.end(), c) - row.fields.begin());
    while (rd->next(&row)) {
      std::vector<std::string> v;
      for (std::size_t i : at) v.push_back(i < row.fields.size() ? row.fields[i] : "?");
      out.push_back(v);
    }
    return out;
  };
  const auto run_rows = columns(tmp / "run/observations.csv");
  EXPECT_GT(run_rows.size(), 40u);
  EXPECT_EQ(run_rows, columns(tmp / "replay/observations.csv"));
}
