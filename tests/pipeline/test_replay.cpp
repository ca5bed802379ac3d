// Tests of `nbv replay`, end to end through the built binary: a sequence recorded by
// `nbv run --record` replays to the live run's estimates and recommendations, its EuRoC/ASL copy
// to the same, a sequence warped through a known unrectified stereo model is rectified back and
// localizes the targets within 3 sigma, and every bad input gets its own clear error (or, for a
// single bad frame, a counted skip). Plus library-level checks of replaySequence().
#include <Eigen/LU>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>

#include "nbv/io/rectify.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/pipeline/replay.hpp"
#include "nbv_test/asl_copy.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/rectify_support.hpp"
#include "pipeline/replay_fixture.hpp"

namespace nbv::replay_test {
namespace {

using nbv::test::defaultScenePath;

[[maybe_unused]] auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ReplayCleanup);

const char* const kStepMm = "2";  // travel between recorded frames (run and replay's advice)
constexpr int kLongFrames = 15;   // round trip, ASL copy, memory
constexpr int kShortFrames = 4;   // bad-input cases

/// A live run and its recording (`nbv run --out live --record rec`), made once per process.
struct Recording {
  fs::path live, rec;
  std::string error;  ///< non-empty when making it failed
};

Recording record(const std::string& name, int steps, const std::vector<std::string>& extra = {}) {
  Recording r;
  const fs::path dir = replayRoot() / ("recording_" + name);
  fs::create_directories(dir);
  r.live = dir / "live";
  r.rec = dir / "rec";
  std::vector<std::string> args{
      "run",   "--scene", defaultScenePath(), "--steps",  std::to_string(steps), "--step-mm",
      kStepMm, "--out",   r.live.string(),    "--record", r.rec.string()};
  args.insert(args.end(), extra.begin(), extra.end());
  const CommandResult c = runNbv(args, dir);
  if (c.exit_code != 0)
    r.error = c.command + " failed (" + std::to_string(c.exit_code) + "): " + c.err;
  return r;
}

const Recording& longRecording() {
  static const Recording r = record("long", kLongFrames);
  return r;
}
const Recording& shortRecording() {
  static const Recording r = record("short", kShortFrames);
  return r;
}

/// Copies a nbv-layout sequence (all files, recursively).
void copySequence(const fs::path& from, const fs::path& to) {
  fs::create_directories(to);
  fs::copy(from, to, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
}

std::vector<int> trajectoryFrames(const std::string& out_dir) {
  const Table t = readTable(out_dir + "/trajectory.csv");
  std::vector<int> frames;
  for (std::size_t i = 0; i < t.rows.size(); ++i) frames.push_back(std::stoi(t.text(i, "frame")));
  return frames;
}

std::set<int> observedFrames(const std::string& out_dir) {
  const Table t = readTable(out_dir + "/observations.csv");
  std::set<int> frames;
  for (std::size_t i = 0; i < t.rows.size(); ++i) frames.insert(std::stoi(t.text(i, "frame")));
  return frames;
}

/// Every observation row of `replay` matches `live`: same frames, tags, pixels, poses, and the
/// fused estimates and covariances to 1e-9.
void expectSameObservations(const std::string& live_dir, const std::string& replay_dir) {
  const Table live = readTable(live_dir + "/observations.csv");
  const Table rep = readTable(replay_dir + "/observations.csv");
  // The replay's log is the live one's with the recorded clock appended (timestamp_ns).
  std::vector<std::string> expected_header = live.header;
  expected_header.push_back("timestamp_ns");
  ASSERT_EQ(rep.header, expected_header);
  ASSERT_FALSE(live.rows.empty()) << "the live run observed nothing";
  ASSERT_EQ(live.rows.size(), rep.rows.size());
  for (std::size_t i = 0; i < live.rows.size(); ++i) {
    EXPECT_EQ(live.text(i, "frame"), rep.text(i, "frame")) << "row " << i;
    EXPECT_EQ(live.text(i, "tag_id"), rep.text(i, "tag_id")) << "row " << i;
    for (const char* c : {"cam_x", "cam_y", "cam_theta", "u_left", "u_right", "x_left", "x_right",
                          "est_x", "est_y", "cov_xx", "cov_xy", "cov_yy", "true_x", "true_y"})
      EXPECT_TRUE(near9(live.num(i, c), rep.num(i, c)))
          << c << " row " << i << ": live " << live.text(i, c) << " replay " << rep.text(i, c);
  }
}

/// The final estimates of summary.json agree to 1e-9.
void expectSameSummaryEstimates(const std::string& live_dir, const std::string& replay_dir) {
  const auto live = readJson(live_dir + "/summary.json");
  const auto rep = readJson(replay_dir + "/summary.json");
  ASSERT_TRUE(live.contains("targets"));
  ASSERT_TRUE(rep.contains("targets"));
  ASSERT_EQ(live["targets"].size(), rep["targets"].size());
  ASSERT_FALSE(live["targets"].empty());
  for (const auto& [id, t] : live["targets"].items()) {
    ASSERT_TRUE(rep["targets"].contains(id)) << "target " << id;
    const auto& r = rep["targets"][id];
    for (int k = 0; k < 2; ++k) {
      EXPECT_TRUE(near9(t["estimate"][k].get<double>(), r["estimate"][k].get<double>()))
          << "target " << id;
      for (int l = 0; l < 2; ++l)
        EXPECT_TRUE(near9(t["covariance"][k][l].get<double>(), r["covariance"][k][l].get<double>()))
            << "target " << id;
    }
    EXPECT_EQ(t["updates"], r["updates"]) << "target " << id;
  }
}

class Replay : public ::testing::Test {
 protected:
  TempDir scratch_;
  std::string out(const std::string& name = "out") const { return scratch_ / name; }
  CommandResult replay(const std::string& seq, const std::string& out_dir,
                       std::vector<std::string> extra = {}) const {
    std::vector<std::string> args{"replay", seq, "--out", out_dir, "--step-mm", kStepMm};
    args.insert(args.end(), extra.begin(), extra.end());
    return runNbv(args, scratch_.path());
  }
};

// ---------------------------------------------------------------------------------------------
// Round trip

TEST_F(Replay, RoundTripOfARecordedRunGivesTheLiveEstimates) {
  const Recording& r = longRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const CommandResult c = replay(r.rec.string(), out());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  expectSameObservations(r.live.string(), out());
  expectSameSummaryEstimates(r.live.string(), out());
  const auto s = readJson(out("out/summary.json"));
  EXPECT_EQ(s["frames"], kLongFrames);
  EXPECT_EQ(s["frames_in_sequence"], kLongFrames);
  EXPECT_EQ(s["frames_skipped"], 0);
  EXPECT_TRUE(s["skipped_frames"].empty());
  EXPECT_EQ(s["layout"], "design");
  EXPECT_EQ(s["rectified"], false);
  // The progress line on stderr reaches the last frame; stdout names the output folder.
  EXPECT_NE(c.err.find("nbv replay: frame " + std::to_string(kLongFrames) + "/" +
                       std::to_string(kLongFrames)),
            std::string::npos)
      << c.err;
  EXPECT_NE(c.out.find(out()), std::string::npos) << c.out;
}

TEST_F(Replay, RecommendationIsThePoseTheLiveRunMovedTo) {
  // The live run moved to the controller's decision after each frame, so the replay's
  // recommendation after frame k (nbv_x, nbv_y, nbv_theta) is the live pose of frame k + 1, and
  // its predicted trace (objective) and relative NBV (p_x, p_z) are the live run's.
  const Recording& r = longRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const CommandResult c = replay(r.rec.string(), out());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const Table live = readTable(r.live.string() + "/trajectory.csv");
  const Table rep = readTable(out("out/trajectory.csv"));
  ASSERT_EQ(live.rows.size(), static_cast<std::size_t>(kLongFrames));
  ASSERT_EQ(rep.rows.size(), live.rows.size());
  for (const char* c2 : {"nbv_x", "nbv_y", "nbv_theta"})
    EXPECT_NE(std::find(rep.header.begin(), rep.header.end(), c2), rep.header.end()) << c2;
  int planned = 0;
  for (std::size_t k = 0; k < rep.rows.size(); ++k) {
    for (const char* c2 : {"frame", "x", "y", "theta"})
      EXPECT_TRUE(near9(live.num(k, c2), rep.num(k, c2))) << c2 << " frame " << k;
    if (live.text(k, "objective").empty()) {
      // Nothing seen yet (no estimate): no plan, no recommendation, and the live run stayed.
      for (const char* c2 : {"p_x", "p_z", "objective", "nbv_x", "nbv_y", "nbv_theta"})
        EXPECT_TRUE(rep.text(k, c2).empty()) << c2 << " frame " << k;
      if (k + 1 < rep.rows.size()) {
        for (const char* c2 : {"x", "y", "theta"})
          EXPECT_EQ(live.num(k + 1, c2), live.num(k, c2)) << c2 << " frame " << k;
      }
      continue;
    }
    ++planned;
    for (const char* c2 : {"p_x", "p_z", "objective"})
      EXPECT_TRUE(near9(live.num(k, c2), rep.num(k, c2))) << c2 << " frame " << k;
    // The predicted trace at the recommended view is a positive number.
    EXPECT_GT(rep.num(k, "objective"), 0.0) << "frame " << k;
    if (k + 1 < rep.rows.size()) {
      EXPECT_TRUE(near9(rep.num(k, "nbv_x"), live.num(k + 1, "x"))) << "frame " << k;
      EXPECT_TRUE(near9(rep.num(k, "nbv_y"), live.num(k + 1, "y"))) << "frame " << k;
      EXPECT_TRUE(near9(rep.num(k, "nbv_theta"), live.num(k + 1, "theta"))) << "frame " << k;
    }
  }
  // The recording moved: most frames were planned from.
  EXPECT_GE(planned, kLongFrames - 2);
}

TEST_F(Replay, WithTargetsTheErrorsAgainstTheTruthAreReported) {
  const Recording& r = shortRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const CommandResult c = replay(r.rec.string(), out());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  std::string why;
  const auto truth = readTargetsCsv(r.rec.string() + "/targets.csv", &why);
  ASSERT_TRUE(truth) << why;
  const auto s = readJson(out("out/summary.json"));
  ASSERT_EQ(s["targets"].size(), truth->size());
  double sum = 0;
  for (const auto& [id, x] : *truth) {
    const auto& t = s["targets"][std::to_string(id)];
    ASSERT_TRUE(t.contains("error_m")) << "target " << id;
    const Vec2 est(t["estimate"][0].get<double>(), t["estimate"][1].get<double>());
    EXPECT_NEAR(t["error_m"].get<double>(), (est - x).norm(), 1e-12) << "target " << id;
    EXPECT_DOUBLE_EQ(t["truth"][0].get<double>(), x.x());
    EXPECT_DOUBLE_EQ(t["truth"][1].get<double>(), x.y());
    sum += (est - x).norm();
  }
  EXPECT_NEAR(s["mean_error_m"].get<double>(), sum / static_cast<double>(truth->size()), 1e-12);
  // observations.csv carries the truth on every row.
  const Table obs = readTable(out("out/observations.csv"));
  ASSERT_FALSE(obs.rows.empty());
  for (std::size_t i = 0; i < obs.rows.size(); ++i) EXPECT_FALSE(obs.text(i, "true_x").empty());

  // Every fusion on the same (recorded) observations: the side-by-side kalman of the default run
  // (subpixel) is what --fusion kalman reports at the top level, the default's estimate is the
  // kalman run's side-by-side subpixel one, and the cells hold the truth.
  EXPECT_EQ(s["fusion"], "subpixel");
  const CommandResult ck = replay(r.rec.string(), out("out_kalman"), {"--fusion", "kalman"});
  ASSERT_EQ(ck.exit_code, 0) << ck.command << "\n" << ck.err;
  const auto sk = readJson(out("out_kalman/summary.json"));
  EXPECT_EQ(sk["fusion"], "kalman");
  for (const auto& [id, x] : *truth) {
    const auto& t = s["targets"][std::to_string(id)];
    const auto& k = sk["targets"][std::to_string(id)];
    for (int i = 0; i < 2; ++i) {
      EXPECT_TRUE(near9(t["fusions"]["kalman"]["estimate"][i].get<double>(),
                        k["estimate"][i].get<double>()))
          << "target " << id;
      EXPECT_TRUE(near9(t["estimate"][i].get<double>(),
                        k["fusions"]["subpixel"]["estimate"][i].get<double>()))
          << "target " << id;
    }
    EXPECT_EQ(t["fusions"]["cells"]["contains_truth"], true) << "target " << id;
    EXPECT_TRUE(t["fusions"]["cells"]["nees"].is_number()) << "target " << id;
    EXPECT_TRUE(t["fusions"]["kalman"]["nees"].is_number()) << "target " << id;
  }
  EXPECT_TRUE(s["fusion_means"]["cells"]["frac_contains_truth"].is_number());
  EXPECT_TRUE(sk["fusion_means"]["kalman"]["mean_nees"].is_number());

  // Without targets.csv there is nothing to compare with: no errors, empty truth columns.
  const fs::path seq = scratch_.path() / "no_targets";
  copySequence(r.rec, seq);
  fs::remove(seq / "targets.csv");
  const CommandResult c2 = replay(seq.string(), out("out2"));
  ASSERT_EQ(c2.exit_code, 0) << c2.command << "\n" << c2.err;
  const auto s2 = readJson(out("out2/summary.json"));
  EXPECT_TRUE(s2["mean_error_m"].is_null());
  EXPECT_FALSE(s2["targets"].empty());
  for (const auto& [id, t] : s2["targets"].items()) EXPECT_FALSE(t.contains("error_m")) << id;
  const Table obs2 = readTable(out("out2/observations.csv"));
  ASSERT_FALSE(obs2.rows.empty());
  for (std::size_t i = 0; i < obs2.rows.size(); ++i) EXPECT_TRUE(obs2.text(i, "true_x").empty());
}

TEST_F(Replay, WithoutPosesTheRigIsFixedAtTheOrigin) {
  const Recording& r = shortRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path seq = scratch_.path() / "no_poses";
  copySequence(r.rec, seq);
  fs::remove(seq / "poses.csv");
  const CommandResult c = replay(seq.string(), out());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const Table tr = readTable(out("out/trajectory.csv"));
  ASSERT_EQ(tr.rows.size(), static_cast<std::size_t>(kShortFrames));
  for (std::size_t k = 0; k < tr.rows.size(); ++k)
    for (const char* col : {"x", "y", "theta"}) EXPECT_EQ(tr.num(k, col), 0.0) << col << " " << k;
  // Each tag's first estimate is its first measurement; seen from the origin instead of the
  // live pose p_f of that frame it is x_origin = R(0) R(theta_f)^T (x_live - r_f).
  const Table live = readTable(r.live.string() + "/observations.csv");
  const Table rep = readTable(out("out/observations.csv"));
  ASSERT_EQ(rep.rows.size(), live.rows.size());
  const Pose2 origin{};
  std::set<std::string> seen;
  int compared = 0;
  for (std::size_t i = 0; i < live.rows.size(); ++i) {
    ASSERT_EQ(rep.text(i, "tag_id"), live.text(i, "tag_id"));
    ASSERT_EQ(rep.text(i, "frame"), live.text(i, "frame"));
    EXPECT_EQ(rep.num(i, "cam_x"), 0.0);
    EXPECT_EQ(rep.num(i, "cam_y"), 0.0);
    EXPECT_EQ(rep.num(i, "cam_theta"), 0.0);
    if (!seen.insert(live.text(i, "tag_id")).second) continue;
    const Pose2 pf{Vec2(live.num(i, "cam_x"), live.num(i, "cam_y")), live.num(i, "cam_theta")};
    const Vec2 expected =
        origin.toGlobal(pf.toCamera(Vec2(live.num(i, "est_x"), live.num(i, "est_y"))));
    EXPECT_NEAR(rep.num(i, "est_x"), expected.x(), 1e-9) << "tag " << rep.text(i, "tag_id");
    EXPECT_NEAR(rep.num(i, "est_y"), expected.y(), 1e-9) << "tag " << rep.text(i, "tag_id");
    ++compared;
  }
  EXPECT_EQ(compared, 4);  // the default scene's four tags
}

TEST_F(Replay, DumpFramesWritesAnnotatedFramesWithTheMap) {
  const Recording& r = shortRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const CommandResult c = replay(r.rec.string(), out(), {"--dump-frames", "2"});
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(out("out/frames")))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"000000.png", "000002.png"}));
  for (const auto& n : names) {
    const cv::Mat img = cv::imread(out("out/frames/" + n), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << n;
    // Both camera images side by side (wider than one) and the map: a composed, coloured frame.
    EXPECT_GT(img.cols, 1024) << n;
    cv::Mat channels[3];
    cv::split(img, channels);
    EXPECT_GT(cv::norm(channels[0], channels[2], cv::NORM_L1), 0.0) << n << " has no colour";
  }
}

// ---------------------------------------------------------------------------------------------
// EuRoC/ASL layout

TEST_F(Replay, AslCopyOfTheRecordingGivesTheSameResult) {
  const Recording& r = longRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path asl = scratch_.path() / "asl";
  std::string why;
  ASSERT_TRUE(test::writeAslCopy(r.rec.string(), asl.string(), &why)) << why;
  // The ASL layout has no rig file of its own: the rig comes from --rig.
  fs::remove(asl / "rig.yaml");
  // Pairs are matched by timestamp, not by line: list cam1's images in reverse order.
  {
    const Table cam1 = readTable((asl / "mav0/cam1/data.csv").string());
    std::string text = "#timestamp [ns],filename\n";
    for (auto it = cam1.rows.rbegin(); it != cam1.rows.rend(); ++it)
      text += (*it)[0] + "," + (*it)[1] + "\n";
    writeText((asl / "mav0/cam1/data.csv").string(), text);
  }
  ASSERT_FALSE(fs::exists(asl / "left"));
  const CommandResult c = replay(asl.string(), out(), {"--rig", (r.rec / "rig.yaml").string()});
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  expectSameObservations(r.live.string(), out());
  expectSameSummaryEstimates(r.live.string(), out());
  const auto s = readJson(out("out/summary.json"));
  EXPECT_EQ(s["layout"], "asl");
  EXPECT_EQ(s["frames"], kLongFrames);
  // The recording's own noise model (noise.yaml, written by run --record) is the one replayed.
  EXPECT_EQ(s["detector_noise"]["source"], (asl / "noise.yaml").string());
  EXPECT_EQ(s["frames_skipped"], 0);
}

TEST_F(Replay, AslWithoutRigOptionNamesTheMissingRigFile) {
  const Recording& r = shortRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path asl = scratch_.path() / "asl";
  std::string why;
  ASSERT_TRUE(test::writeAslCopy(r.rec.string(), asl.string(), &why)) << why;
  fs::remove(asl / "rig.yaml");
  const CommandResult c = replay(asl.string(), out());
  EXPECT_NE(c.exit_code, 0);
  EXPECT_NE(c.err.find((asl / "rig.yaml").string()), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("cannot open rig file"), std::string::npos) << c.err;
}

TEST_F(Replay, AslImageWithoutPartnerTimestampIsSkippedAndCounted) {
  const Recording& r = shortRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  const fs::path asl = scratch_.path() / "asl";
  std::string why;
  ASSERT_TRUE(test::writeAslCopy(r.rec.string(), asl.string(), &why)) << why;
  // Drop frame 1's right image from cam1's list: its left image has no partner.
  const Table cam1 = readTable((asl / "mav0/cam1/data.csv").string());
  ASSERT_EQ(cam1.rows.size(), static_cast<std::size_t>(kShortFrames));
  std::string text = "#timestamp [ns],filename\n";
  for (std::size_t i = 0; i < cam1.rows.size(); ++i)
    if (i != 1) text += cam1.rows[i][0] + "," + cam1.rows[i][1] + "\n";
  writeText((asl / "mav0/cam1/data.csv").string(), text);
  const CommandResult c = replay(asl.string(), out());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const std::string left = (asl / "mav0/cam0/data" / cam1.rows[1][1]).string();
  EXPECT_NE(c.err.find(left), std::string::npos) << c.err;
  const auto s = readJson(out("out/summary.json"));
  EXPECT_EQ(s["frames_skipped"], 1);
  EXPECT_EQ(s["frames"], kShortFrames - 1);
  ASSERT_EQ(s["skipped_frames"].size(), 1u);
  EXPECT_EQ(s["skipped_frames"][0]["frame"], 1);
  EXPECT_NE(s["skipped_frames"][0]["reason"].get<std::string>().find("same timestamp"),
            std::string::npos);
  EXPECT_EQ(trajectoryFrames(out()), (std::vector<int>{0, 2, 3}));
}

// ---------------------------------------------------------------------------------------------
// Unrectified input

TEST_F(Replay, WarpedSequenceIsRectifiedAndLocalizesTheTargetsWithin3Sigma) {
  // A synthetic unrectified model around the default rig; its rectification (stereoRectify,
  // alpha 0) defines the rectified rig the scene is rendered with. The recorded (rectified)
  // images are then warped into what the model's distorted, rotated cameras would see, and the
  // rig file gets the full model: replay must rectify them back.
  const StereoRig nominal;
  const StereoModel model = test::syntheticStereoModel(nominal);
  std::string why;
  const auto rectifier =
      Rectifier::create(model, cv::Size(nominal.image_width, nominal.image_height), &why);
  ASSERT_TRUE(rectifier) << why;
  const StereoRig rect_rig = rectifier->rectifiedRig();
  // The rectified rig differs from the nominal one (so using the wrong one would show).
  ASSERT_GT(std::abs(rect_rig.focal_px - nominal.focal_px), 1.0);

  RigFile rect_only;
  rect_only.rig = rect_rig;
  const std::string rect_rig_path = scratch_ / "rectified_rig.yaml";
  ASSERT_TRUE(saveRigFile(rect_rig_path, rect_only, &why)) << why;
  const fs::path live = scratch_.path() / "live", seq = scratch_.path() / "seq";
  const CommandResult run = runNbv({"run", "--scene", defaultScenePath(), "--rig", rect_rig_path,
                                    "--steps", std::to_string(kLongFrames), "--step-mm", kStepMm,
                                    "--out", live.string(), "--record", seq.string()},
                                   scratch_.path());
  ASSERT_EQ(run.exit_code, 0) << run.command << "\n" << run.err;

  const test::Unrectifier unrectifier(*rectifier);
  for (const auto& e : fs::directory_iterator(seq / "left")) {
    const std::string name = e.path().filename().string();
    const cv::Mat l = cv::imread((seq / "left" / name).string(), cv::IMREAD_UNCHANGED);
    const cv::Mat r = cv::imread((seq / "right" / name).string(), cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(l.empty() || r.empty()) << name;
    cv::Mat raw_l, raw_r;
    unrectifier.apply(l, r, &raw_l, &raw_r);
    // The warp really changes the images (distortion and the right camera's rotation).
    ASSERT_GT(cv::norm(l, raw_l, cv::NORM_L1) / static_cast<double>(l.total()), 1.0) << name;
    ASSERT_TRUE(cv::imwrite((seq / "left" / name).string(), raw_l));
    ASSERT_TRUE(cv::imwrite((seq / "right" / name).string(), raw_r));
  }
  // The warped images are a raw camera's now, not the renders the run's noise model describes:
  // like a real recording they have no noise.yaml (replay takes the recorded images' model).
  fs::remove(seq / "noise.yaml");
  RigFile full;
  full.rig = rect_rig;
  full.model = model;
  ASSERT_TRUE(saveRigFile((seq / "rig.yaml").string(), full, &why)) << why;

  const CommandResult c = replay(seq.string(), out());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const auto s = readJson(out("out/summary.json"));
  EXPECT_EQ(s["rectified"], true);
  EXPECT_EQ(s["frames"], kLongFrames);
  EXPECT_EQ(s["detector_noise"]["source"], "built-in (recorded images)");
  EXPECT_TRUE(near9(s["rig"]["focal_px"].get<double>(), rect_rig.focal_px));
  EXPECT_TRUE(near9(s["rig"]["baseline_m"].get<double>(), rect_rig.baseline_m));
  EXPECT_TRUE(near9(s["rig"]["cx"].get<double>(), rect_rig.cx));
  const auto truth = readTargetsCsv((seq / "targets.csv").string(), &why);
  ASSERT_TRUE(truth) << why;
  ASSERT_EQ(s["targets"].size(), truth->size());

  auto mahalanobis = [](const nlohmann::json& t, const Vec2& x) {
    const Vec2 est(t["estimate"][0].get<double>(), t["estimate"][1].get<double>());
    Mat2 P;
    P << t["covariance"][0][0].get<double>(), t["covariance"][0][1].get<double>(),
        t["covariance"][1][0].get<double>(), t["covariance"][1][1].get<double>();
    const Vec2 e = est - x;
    return std::sqrt(e.dot(P.inverse() * e));
  };
  for (const auto& [id, x] : *truth) {
    const auto& t = s["targets"][std::to_string(id)];
    ASSERT_TRUE(t.contains("estimate")) << "target " << id << " not localized";
    RecordProperty("mahalanobis_tag" + std::to_string(id), std::to_string(mahalanobis(t, x)));
    EXPECT_LT(mahalanobis(t, x), 3.0)
        << "target " << id << ": estimate " << t["estimate"] << " truth " << x.transpose()
        << " covariance " << t["covariance"];
  }

  // Control: the same images read as if already rectified (the rig file without the model) miss
  // the targets by far more than 3 sigma, so the check above does measure the rectification.
  ASSERT_TRUE(saveRigFile((seq / "rig.yaml").string(), rect_only, &why)) << why;
  const CommandResult c2 = replay(seq.string(), out("unrectified"));
  ASSERT_EQ(c2.exit_code, 0) << c2.command << "\n" << c2.err;
  const auto s2 = readJson(out("unrectified/summary.json"));
  EXPECT_EQ(s2["rectified"], false);
  double worst = 0;
  for (const auto& [id, x] : *truth) {
    const std::string key = std::to_string(id);
    if (s2["targets"].contains(key)) worst = std::max(worst, mahalanobis(s2["targets"][key], x));
  }
  RecordProperty("mahalanobis_worst_without_rectification", std::to_string(worst));
  EXPECT_GT(worst, 3.0);
}

// ---------------------------------------------------------------------------------------------
// Bad input that stops the whole replay: non-zero exit, the file (and line) named.

class ReplayBadInput : public Replay {
 protected:
  void SetUp() override {
    ASSERT_TRUE(shortRecording().error.empty()) << shortRecording().error;
    seq_ = scratch_.path() / "seq";
    copySequence(shortRecording().rec, seq_);
  }
  fs::path seq_;
  void expectFailure(const CommandResult& c, const std::vector<std::string>& needles) const {
    EXPECT_NE(c.exit_code, 0) << c.command;
    EXPECT_NE(c.err.find("nbv replay: error:"), std::string::npos) << c.err;
    for (const auto& n : needles) EXPECT_NE(c.err.find(n), std::string::npos) << n << "\n" << c.err;
  }
  /// Rewrites line `line` (1-based) of a text file.
  static void replaceLine(const fs::path& file, int line, const std::string& text) {
    std::istringstream in(readText(file.string()));
    std::string l, all;
    for (int i = 1; std::getline(in, l); ++i) all += (i == line ? text : l) + "\n";
    writeText(file.string(), all);
  }
};

TEST_F(ReplayBadInput, MissingRigFile) {
  fs::remove(seq_ / "rig.yaml");
  expectFailure(replay(seq_.string(), out()),
                {(seq_ / "rig.yaml").string(), "cannot open rig file"});
}

TEST_F(ReplayBadInput, MissingRigFileGivenByOption) {
  const std::string rig = scratch_ / "nowhere/rig.yaml";
  expectFailure(replay(seq_.string(), out(), {"--rig", rig}), {rig, "cannot open rig file"});
}

TEST_F(ReplayBadInput, EmptyFolder) {
  const fs::path empty = scratch_.path() / "empty";
  fs::create_directories(empty);
  // Given a rig, the folder itself is reported as holding no sequence.
  expectFailure(replay(empty.string(), out(), {"--rig", (seq_ / "rig.yaml").string()}),
                {empty.string(), "empty or unknown sequence folder"});
  // Without one, the same: the folder is listed before its rig is read (a rig without an image
  // size takes the first frame's).
  expectFailure(replay(empty.string(), out("out2")),
                {empty.string(), "empty or unknown sequence folder"});
}

TEST_F(ReplayBadInput, EmptyLeftAndRightFolders) {
  fs::remove_all(seq_ / "left");
  fs::remove_all(seq_ / "right");
  fs::create_directories(seq_ / "left");
  fs::create_directories(seq_ / "right");
  expectFailure(replay(seq_.string(), out()), {seq_.string(), "empty sequence"});
}

TEST_F(ReplayBadInput, NoSuchFolder) {
  const std::string missing = scratch_ / "missing";
  expectFailure(replay(missing, out()), {missing, "no such sequence folder"});
}

TEST_F(ReplayBadInput, PosesMalformedRowNamesFileAndLine) {
  replaceLine(seq_ / "poses.csv", 3, "1,-1.5,0.0");
  expectFailure(replay(seq_.string(), out()),
                {(seq_ / "poses.csv").string() + ":3", "expected 4 fields"});
}

TEST_F(ReplayBadInput, PosesNaNNamesFileLineAndColumn) {
  replaceLine(seq_ / "poses.csv", 4, "2,-1.5,nan,0.0");
  expectFailure(replay(seq_.string(), out()),
                {(seq_ / "poses.csv").string() + ":4", "'nan' is not a finite number", "y"});
}

TEST_F(ReplayBadInput, TargetsMalformedRowNamesFileAndLine) {
  replaceLine(seq_ / "targets.csv", 2, "0,abc,0.35");
  expectFailure(replay(seq_.string(), out()), {(seq_ / "targets.csv").string() + ":2", "'abc'"});
}

TEST_F(ReplayBadInput, EveryFrameUnusableFailsButKeepsTheSummary) {
  for (int k = 0; k < kShortFrames; ++k)
    writeText((seq_ / "left" / frameFileName(k)).string(), "x");
  const CommandResult c = replay(seq_.string(), out());
  expectFailure(c, {"no usable frame", (seq_ / "left" / frameFileName(0)).string()});
  const auto s = readJson(out("out/summary.json"));
  EXPECT_EQ(s["frames"], 0);
  EXPECT_EQ(s["frames_skipped"], kShortFrames);
}

// ---------------------------------------------------------------------------------------------
// A bad frame is reported (file named), skipped and counted; the other frames are used.

class ReplayBadFrame : public ReplayBadInput {
 protected:
  /// Replays seq_, expects success with frame `bad` skipped for a reason holding `needles`.
  void expectSkipped(int bad, const std::vector<std::string>& needles) const {
    const CommandResult c = replay(seq_.string(), out());
    ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
    EXPECT_NE(c.err.find("warning: skipped a frame"), std::string::npos) << c.err;
    for (const auto& n : needles) EXPECT_NE(c.err.find(n), std::string::npos) << n << "\n" << c.err;
    const auto s = readJson(out("out/summary.json"));
    EXPECT_EQ(s["frames_skipped"], 1);
    EXPECT_EQ(s["frames"], kShortFrames - 1);
    ASSERT_EQ(s["skipped_frames"].size(), 1u);
    EXPECT_EQ(s["skipped_frames"][0]["frame"], bad);
    const std::string reason = s["skipped_frames"][0]["reason"].get<std::string>();
    for (const auto& n : needles)
      EXPECT_NE(reason.find(n), std::string::npos) << n << "\n" << reason;
    std::vector<int> expected;
    for (int k = 0; k < kShortFrames; ++k)
      if (k != bad) expected.push_back(k);
    EXPECT_EQ(trajectoryFrames(out()), expected);
    // The other frames' observations are all there: those of the live run but the bad frame.
    std::set<int> live_observed = observedFrames(shortRecording().live.string());
    live_observed.erase(bad);
    EXPECT_EQ(observedFrames(out()), live_observed);
    EXPECT_GE(live_observed.size(), static_cast<std::size_t>(kShortFrames - 2));
    // The estimates are those of the remaining frames: the last one still updates every tag.
    EXPECT_EQ(s["targets"].size(), 4u);
  }
  std::string left(int k) const { return (seq_ / "left" / frameFileName(k)).string(); }
  std::string right(int k) const { return (seq_ / "right" / frameFileName(k)).string(); }
};

TEST_F(ReplayBadFrame, LeftFrameWithoutItsRightFrame) {
  fs::remove(right(2));
  expectSkipped(2, {left(2), right(2), "without its right frame"});
}

TEST_F(ReplayBadFrame, RightFrameWithoutItsLeftFrame) {
  fs::remove(left(1));
  expectSkipped(1, {right(1), "without its left frame"});
}

TEST_F(ReplayBadFrame, LeftAndRightSizesDiffer) {
  const cv::Mat r = cv::imread(right(1), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(r.empty());
  ASSERT_TRUE(cv::imwrite(right(1), r(cv::Rect(0, 0, 640, 480)).clone()));
  expectSkipped(1, {left(1) + " is 1024x768", right(1) + " is 640x480"});
}

TEST_F(ReplayBadFrame, SizesDifferFromTheRig) {
  for (const std::string& p : {left(3), right(3)}) {
    const cv::Mat img = cv::imread(p, cv::IMREAD_UNCHANGED);
    ASSERT_FALSE(img.empty());
    ASSERT_TRUE(cv::imwrite(p, img(cv::Rect(0, 0, 640, 480)).clone()));
  }
  expectSkipped(3, {left(3) + " is 640x480", "the rig says 1024x768"});
}

TEST_F(ReplayBadFrame, UnreadablePng) {
  writeText(left(2), "this is not a PNG image\n");
  expectSkipped(2, {left(2), "not a PNG image"});
}

TEST_F(ReplayBadFrame, TruncatedPng) {
  fs::resize_file(right(1), fs::file_size(right(1)) / 2);
  expectSkipped(1, {right(1), "truncated PNG"});
}

TEST_F(ReplayBadFrame, FrameWithoutAPoseRow) {
  // poses.csv: header, then frames 0..3 on lines 2..5; drop frame 2's row.
  const std::string text = readText((seq_ / "poses.csv").string());
  std::istringstream in(text);
  std::string l, kept;
  for (int i = 1; std::getline(in, l); ++i)
    if (i != 4) kept += l + "\n";
  writeText((seq_ / "poses.csv").string(), kept);
  expectSkipped(2, {(seq_ / "poses.csv").string(), "no row for frame 2"});
}

// ---------------------------------------------------------------------------------------------
// Streaming

TEST_F(Replay, MemoryStaysFlatInTheSequenceLength) {
  // The same recording replayed as 5 frames and as 45 (its frames repeated): holding the extra
  // 40 pairs would take 40 x 2 x 0.79 MB = 63 MB; a streaming replay's peak memory barely moves.
  const Recording& r = longRecording();
  ASSERT_TRUE(r.error.empty()) << r.error;
  std::string why;
  const auto poses = readPosesCsv((r.rec / "poses.csv").string(), &why);
  ASSERT_TRUE(poses) << why;
  auto makeSequence = [&](const fs::path& dir, int frames) {
    fs::create_directories(dir / "left");
    fs::create_directories(dir / "right");
    fs::copy_file(r.rec / "rig.yaml", dir / "rig.yaml");
    std::string text = "frame,x,y,theta\n";
    for (int k = 0; k < frames; ++k) {
      const int src = k % kLongFrames;
      for (const char* side : {"left", "right"})
        fs::copy_file(r.rec / side / frameFileName(src), dir / side / frameFileName(k));
      const Pose2& p = (*poses)[static_cast<std::size_t>(src)].second;
      text += std::to_string(k) + "," + csv::formatDouble(p.r.x()) + "," +
              csv::formatDouble(p.r.y()) + "," + csv::formatDouble(p.theta) + "\n";
    }
    writeText((dir / "poses.csv").string(), text);
  };
  const fs::path short_seq = scratch_.path() / "short", long_seq = scratch_.path() / "long";
  makeSequence(short_seq, 5);
  makeSequence(long_seq, 45);
  auto peak = [&](const fs::path& seq, const std::string& name) {
    const CommandResult c = runNbv(
        {"replay", seq.string(), "--out", out(name), "--step-mm", kStepMm}, scratch_.path(), true);
    EXPECT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
    return c.max_rss_kb;
  };
  const long short_kb = peak(short_seq, "short_out");
  const long long_kb = peak(long_seq, "long_out");
  RecordProperty("peak_rss_kb_5_frames", std::to_string(short_kb));
  RecordProperty("peak_rss_kb_45_frames", std::to_string(long_kb));
  EXPECT_EQ(readJson(out("long_out/summary.json"))["frames"], 45);
  ASSERT_GT(short_kb, 0);
  EXPECT_LT(long_kb - short_kb, 16 * 1024)
      << "peak RSS " << short_kb << " kB for 5 frames, " << long_kb << " kB for 45 frames";
}

// ---------------------------------------------------------------------------------------------
// Library level

TEST(ReplayLibrary, ReportsSkippedFramesThroughProgressAndStats) {
  ASSERT_TRUE(shortRecording().error.empty()) << shortRecording().error;
  TempDir scratch;
  const fs::path seq = scratch.path() / "seq";
  copySequence(shortRecording().rec, seq);
  fs::resize_file(seq / "left" / frameFileName(1), 100);
  ReplayOptions opt;
  opt.sequence_dir = seq.string();
  opt.session.out_dir = scratch / "out";
  opt.session.planner.step_m = 2e-3;
  opt.session.planner.baseline_step_m = 2e-3;
  std::vector<ReplayProgress> reports;
  ReplayStats stats;
  std::string why;
  ASSERT_TRUE(replaySequence(
      opt, [&](const ReplayProgress& p) { reports.push_back(p); }, nullptr, &stats, &why))
      << why;
  EXPECT_EQ(stats.frames, kShortFrames - 1);
  EXPECT_EQ(stats.skipped, 1);
  EXPECT_FALSE(stats.rectified);
  EXPECT_FALSE(stats.stopped);
  int skipped_reports = 0;
  for (const auto& p : reports) {
    EXPECT_EQ(p.frames, static_cast<std::size_t>(kShortFrames));
    EXPECT_LE(p.frame, p.frames);
    if (!p.skipped.empty()) {
      ++skipped_reports;
      EXPECT_NE(p.skipped.find((seq / "left" / frameFileName(1)).string()), std::string::npos)
          << p.skipped;
    }
  }
  EXPECT_EQ(skipped_reports, 1);
  // The last report is the end of the sequence, with a finite mean trace.
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports.back().frame, static_cast<std::size_t>(kShortFrames));
  EXPECT_TRUE(std::isfinite(reports.back().mean_trace));
}

TEST(ReplayLibrary, StopFlagEndsTheReplayWithTheOutputsWritten) {
  ASSERT_TRUE(shortRecording().error.empty()) << shortRecording().error;
  TempDir scratch;
  ReplayOptions opt;
  opt.sequence_dir = shortRecording().rec.string();
  opt.session.out_dir = scratch / "out";
  std::atomic<bool> stop{false};
  ReplayStats stats;
  std::string why;
  // Stop after the first used frame: the flag is checked before each next frame.
  ASSERT_TRUE(replaySequence(
      opt,
      [&](const ReplayProgress& p) {
        if (p.skipped.empty()) stop = true;
      },
      &stop, &stats, &why))
      << why;
  EXPECT_TRUE(stats.stopped);
  EXPECT_EQ(stats.frames, 1);
  const auto s = readJson(scratch / "out/summary.json");
  EXPECT_EQ(s["stopped_early"], true);
  EXPECT_EQ(s["frames"], 1);
  EXPECT_EQ(trajectoryFrames(scratch / "out"), (std::vector<int>{0}));
  // What frame 0 computed is kept: an estimate of every tag the live run saw in frame 0.
  const Table live = readTable(shortRecording().live.string() + "/observations.csv");
  std::set<std::string> frame0_tags;
  for (std::size_t i = 0; i < live.rows.size(); ++i)
    if (live.text(i, "frame") == "0") frame0_tags.insert(live.text(i, "tag_id"));
  EXPECT_EQ(s["targets"].size(), frame0_tags.size());
  const Table obs = readTable(scratch / "out/observations.csv");
  EXPECT_EQ(obs.rows.size(), frame0_tags.size());
}

TEST(ReplayLibrary, OpeningFailureNamesTheFile) {
  TempDir scratch;
  ReplayOptions opt;
  opt.sequence_dir = scratch / "missing";
  opt.session.out_dir = scratch / "out";
  ReplayStats stats;
  std::string why;
  EXPECT_FALSE(replaySequence(opt, nullptr, nullptr, &stats, &why));
  EXPECT_NE(why.find(scratch / "missing"), std::string::npos) << why;
}

}  // namespace
}  // namespace nbv::replay_test
