// End-to-end tests of `nbv run`, the closed loop on the default rendered scene.
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "app/cli_fixture.hpp"
#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_tracker.hpp"
#include "nbv/filter/cell_fusion.hpp"
#include "nbv/filter/target_estimate.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/observation_log.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/pipeline/session.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;
using nbv::test::defaultScenePath;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

namespace {

std::vector<ObservationRow> readLog(const std::string& path) {
  std::string why;
  auto rows = readObservationLog(path, &why);
  EXPECT_TRUE(rows.has_value()) << why;
  return rows ? *rows : std::vector<ObservationRow>{};
}

/// Per frame: mean error of the estimates over the tags updated in it, and the worst trace.
struct FrameStats {
  double mean_error = 0, worst_trace = 0;
  int tags = 0;
};
std::map<int, FrameStats> perFrame(const std::vector<ObservationRow>& rows) {
  std::map<int, FrameStats> out;
  for (const ObservationRow& r : rows) {
    if (!r.estimate) continue;  // no estimate of this tag yet
    FrameStats& s = out[r.frame];
    s.mean_error += (*r.estimate - *r.truth).norm();
    s.worst_trace = std::max(s.worst_trace, r.covariance->trace());
    ++s.tags;
  }
  for (auto& [f, s] : out) s.mean_error /= s.tags;
  return out;
}

}  // namespace

// A 300-frame run of the default scene driven by the paper's filter: the error and the worst
// trace fall, the barrier keeps every target in view, the outputs parse, and re-fusing the logged
// pixel columns through the one measurement path reproduces the logged estimates.
TEST(Run, DefaultSceneConvergesAndTheLogReproducesItsEstimates) {
  TempDir tmp;
  const auto r = runNbv("run --steps 300 --fusion kalman --out " + tmp / "run", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("fps"), std::string::npos) << "a progress line on stderr";

  std::string why;
  const auto scene = loadScene(defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  const auto rows = readLog(tmp / "run/observations.csv");
  const auto frames = perFrame(rows);
  ASSERT_EQ(frames.size(), 300u) << "every frame has detections";
  for (const auto& [f, s] : frames) EXPECT_EQ(s.tags, 4) << "frame " << f;
  EXPECT_LT(frames.at(299).mean_error, 0.5 * frames.at(0).mean_error);
  EXPECT_LT(frames.at(299).worst_trace, 0.05 * frames.at(0).worst_trace);

  const auto summary = nlohmann::json::parse(readText(tmp / "run/summary.json"));
  EXPECT_EQ(summary["frames"], 300);
  EXPECT_GT(summary["min_fov_constraint"].get<double>(), 0.0);
  EXPECT_EQ(summary["targets"].size(), 4u);
  for (const char* stage : {"render", "detect", "estimate", "plan"})
    EXPECT_GT(summary["seconds"][stage].get<double>(), 0.0) << stage;
  EXPECT_GT(summary["frames_per_second"].get<double>(), 0.0);
  EXPECT_NEAR(summary["mean_error_m"].get<double>(), frames.at(299).mean_error, 1e-12);

  const std::string traj = readText(tmp / "run/trajectory.csv");
  EXPECT_EQ(traj.rfind("frame,x,y,theta,p_x,p_z,objective\n", 0), 0u);
  EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), 301);

  // Re-fuse: x = quantize(u) - cx, triangulate, rotate, fuse, in log order.
  TargetMap map;
  const PixelNoise noise;
  for (const ObservationRow& o : rows) {
    const auto m = measureColumns(scene->rig, noise, o.camera, o.u_left, o.u_right, &why);
    ASSERT_TRUE(m) << why;
    EXPECT_EQ(m->x_left, o.x_left);
    EXPECT_EQ(m->x_right, o.x_right);
    const TargetEstimate& e = map.update(o.tag_id, m->x_G, m->U_G);
    ASSERT_TRUE(o.estimate && o.covariance) << "frame " << o.frame;
    EXPECT_LT((e.mean - *o.estimate).norm(), 1e-9) << "frame " << o.frame;
    EXPECT_LT((e.cov - *o.covariance).norm(), 1e-9 * o.covariance->norm()) << "frame " << o.frame;
    ASSERT_TRUE(o.truth.has_value());
    EXPECT_EQ(*o.truth, scene->findTag(o.tag_id)->position);
  }
}

// The default fusion, cells: observations.csv carries the cells' estimates (re-fusing the logged
// columns through CellFusion reproduces them), summary.json reports both fusions per target with
// NEES, and the truth stays inside every tag's set.
TEST(Run, CellsDriveAndSummaryReportsBothFusions) {
  TempDir tmp;
  const auto r = runNbv(
      "run --steps 80 --method supremum --pixels integer --fusion cells --out " + tmp / "run", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string why;
  const auto scene = loadScene(defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  const auto rows = readLog(tmp / "run/observations.csv");
  ASSERT_FALSE(rows.empty());
  CellOptions copt;
  copt.margin_px = kDetectedCellMarginPx;
  CellFusion cells(scene->rig, copt);
  KalmanFusion kalman;
  const PixelNoise noise;
  for (const ObservationRow& o : rows) {
    const auto m = measureColumns(scene->rig, noise, o.camera, o.u_left, o.u_right, &why);
    ASSERT_TRUE(m) << why;
    const TargetEstimate& e = cells.update(o.tag_id, Observation{o.camera, *m});
    kalman.update(o.tag_id, Observation{o.camera, *m});
    ASSERT_TRUE(o.estimate && o.covariance) << "frame " << o.frame;
    EXPECT_LT((e.mean - *o.estimate).norm(), 1e-9) << "frame " << o.frame;
    EXPECT_LT((e.cov - *o.covariance).norm(), 1e-9 * o.covariance->norm()) << "frame " << o.frame;
    ASSERT_TRUE(cells.setOf(o.tag_id)->contains(*o.truth, 1e-9)) << "frame " << o.frame;
  }
  const auto s = nlohmann::json::parse(readText(tmp / "run/summary.json"));
  EXPECT_EQ(s["fusion"], "cells");
  ASSERT_EQ(s["targets"].size(), 4u);
  for (const auto& [id, t] : s["targets"].items()) {
    const auto& c = t["fusions"]["cells"];
    const auto& k = t["fusions"]["kalman"];
    EXPECT_EQ(c["contains_truth"], true) << id;
    EXPECT_GT(c["area_m2"].get<double>(), 0.0) << id;
    EXPECT_GE(c["vertices"].get<int>(), 3) << id;
    EXPECT_EQ(c["empty_set_recoveries"], 0) << id;
    EXPECT_FALSE(k.contains("contains_truth")) << id;
    // The reported NEES is e^T P^-1 e of the reported estimate and covariance.
    for (const auto* f : {&c, &k}) {
      const Vec2 e = Vec2((*f)["estimate"][0].get<double>(), (*f)["estimate"][1].get<double>()) -
                     scene->findTag(std::stoi(id))->position;
      Mat2 P;
      P << (*f)["covariance"][0][0].get<double>(), (*f)["covariance"][0][1].get<double>(),
          (*f)["covariance"][1][0].get<double>(), (*f)["covariance"][1][1].get<double>();
      EXPECT_NEAR((*f)["nees"].get<double>(), nees(e, P), 1e-9 * (1 + nees(e, P))) << id;
      EXPECT_NEAR((*f)["error_m"].get<double>(), e.norm(), 1e-12) << id;
    }
    const TargetEstimate* ke = kalman.find(std::stoi(id));
    ASSERT_TRUE(ke);
    EXPECT_NEAR(k["estimate"][0].get<double>(), ke->mean.x(), 1e-9) << id;
  }
  for (const char* f : {"kalman", "cells"}) {
    const auto& m = s["fusion_means"][f];
    EXPECT_EQ(m["targets_with_truth"], 4) << f;
    EXPECT_TRUE(m["mean_nees"].is_number()) << f;
    EXPECT_TRUE(m["mean_error_m"].is_number()) << f;
  }
  EXPECT_EQ(s["fusion_means"]["cells"]["frac_contains_truth"], 1.0);
  EXPECT_EQ(s["fusion_means"]["cells"]["empty_set_recoveries"], 0);
  // A bad fusion name or margin is refused with the option named.
  auto bad = runNbv("run --steps 2 --fusion particles --out " + tmp / "bad", tmp);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--fusion"), std::string::npos) << bad.err;
  bad = runNbv("run --steps 2 --cell-margin-px -1 --out " + tmp / "bad2", tmp);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--cell-margin-px"), std::string::npos) << bad.err;
}

// --record writes the sequence format, and its images are the frames the loop saw: detecting the
// tags in the recorded pairs, in order, the way the loop does (tracking windows) gives exactly the
// logged columns.
TEST(Run, RecordWritesTheFramesTheLoopSaw) {
  TempDir tmp;
  const auto r = runNbv(
      "run --steps 12 --dump-frames 5 --out " + tmp / "run" + " --record " + tmp / "seq", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  namespace fs = std::filesystem;
  for (const char* f : {"rig.yaml", "poses.csv", "targets.csv"})
    EXPECT_TRUE(fs::exists(tmp / (std::string("seq/") + f))) << f;
  for (int k : {0, 5, 10}) {
    char name[32];
    std::snprintf(name, sizeof name, "%06d.png", k);
    EXPECT_TRUE(fs::exists(tmp / (std::string("run/frames/") + name))) << name;
  }
  std::string why;
  auto reader = SequenceReader::open(tmp / "seq", "", &why);
  ASSERT_TRUE(reader) << why;
  ASSERT_EQ(reader->size(), 12u);
  const auto rows = readLog(tmp / "run/observations.csv");
  auto detector = AprilTagDetector::create(DetectorOptions{}, &why);
  ASSERT_TRUE(detector) << why;
  auto detector_right = AprilTagDetector::create(DetectorOptions{}, &why);
  TagTracker track_left(*detector, TrackerOptions{}),
      track_right(*detector_right, TrackerOptions{});
  SequenceFrame frame;
  int checked = 0;
  while (reader->next(&frame, &why) == ReadStatus::Ok) {
    const auto dl = track_left.detect(frame.left), dr = track_right.detect(frame.right);
    for (const ObservationRow& o : rows) {
      if (o.frame != frame.index) continue;
      EXPECT_EQ(o.camera.r, frame.pose->r);
      EXPECT_EQ(o.camera.theta, frame.pose->theta);
      bool found = false;
      for (const auto& d : dl)
        for (const auto& e : dr)
          if (d.id == o.tag_id && e.id == o.tag_id) {
            EXPECT_EQ(d.centre.x, o.u_left);
            EXPECT_EQ(e.centre.x, o.u_right);
            found = true;
          }
      EXPECT_TRUE(found) << "tag " << o.tag_id << " of frame " << o.frame;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 12 * 4);
}

TEST(Run, BadInputIsAClearError) {
  TempDir tmp;
  struct Case {
    std::string args, expect;
  } cases[] = {
      {"--scene " + tmp / "missing.yaml", "missing.yaml"},
      {"--objective bogus", "bogus"},
      {"--steps 0", "--steps: must be an integer in [1, 1000000], got 0"},
      {"--dump-frames -1", "--dump-frames: must be an integer in [0, 1000000], got -1"},
      {"--rig " + tmp / "norig.yaml", "norig.yaml"},
      {"--step-mm -1", "step"},
  };
  for (const Case& c : cases) {
    const auto r = runNbv("run " + c.args + " --out " + tmp / "o", tmp);
    EXPECT_NE(r.exit_code, 0) << c.args;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << c.args << ": " << r.err;
  }
  std::ofstream(tmp / "corrupt.yaml") << "tags: [ {id: 0, x: \n";
  const auto r = runNbv("run --scene " + tmp / "corrupt.yaml" + " --out " + tmp / "o", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("corrupt.yaml"), std::string::npos) << r.err;
}

// Ctrl-C stops the loop cleanly: everything so far is written and summary.json says so.
TEST(Run, InterruptStopsCleanlyWithOutputsWritten) {
  TempDir tmp;
  const std::string out = tmp / "run";
  const std::string cmd = std::string("'") + NBV_BINARY + "' run --steps 100000 --out '" + out +
                          "' >/dev/null 2>'" + (tmp / "err.txt") + "' & pid=$!; " +
                          "for i in $(seq 1 600); do [ -s '" + out +
                          "/trajectory.csv' ] && [ $(wc -l < '" + out +
                          "/trajectory.csv') -gt 5 ] && break; sleep 0.1; done; " +
                          "kill -INT $pid; wait $pid; echo $? > '" + (tmp / "rc.txt") + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(readText(tmp / "rc.txt"), "130\n") << readText(tmp / "err.txt");
  const auto summary = nlohmann::json::parse(readText(out + "/summary.json"));
  EXPECT_TRUE(summary["stopped_early"].get<bool>());
  EXPECT_GT(summary["frames"].get<int>(), 5);
  const std::string traj = readText(out + "/trajectory.csv");
  EXPECT_EQ(std::count(traj.begin(), traj.end(), '\n'), summary["frames"].get<int>() + 1);
}
