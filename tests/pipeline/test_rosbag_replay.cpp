// `nbv replay RUN.bag`: a recording of `nbv run` written as a ROS 1 bag (sensor_msgs/Image mono8
// on /cam0/image_raw and /cam1/image_raw, the frames' clock as header stamps) replays to the same
// estimates as the same images in a folder: observations.csv byte for byte. Also: the bag's
// frames per second are reported beside the folder's (summary.json), and a bag without bag
// support, or with topics nbv cannot choose, is refused with what to do.
#include <chrono>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>

#include "nbv/io/rosbag_sequence.hpp"
#include "nbv_test/data.hpp"
#include "pipeline/replay_fixture.hpp"

namespace nbv::replay_test {
namespace {

[[maybe_unused]] auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ReplayCleanup);

constexpr int kFrames = 12;
constexpr std::int64_t kT0 = 1700000000000000000LL, kPeriod = 50000000LL;

std::string frameName(int k) {
  char name[16];
  std::snprintf(name, sizeof name, "%06d.png", k);
  return name;
}

TEST(RosBagReplay, ABagReplaysToTheSameObservationsAsItsFolder) {
  if (!rosbagSupported()) GTEST_SKIP() << "nbv built without ROS 1 bag support";
  TempDir scratch;
  const fs::path rec = scratch.path() / "rec", live = scratch.path() / "live";
  CommandResult c =
      runNbv({"run", "--scene", nbv::test::defaultScenePath(), "--steps", std::to_string(kFrames),
              "--step-mm", "2", "--out", live.string(), "--record", rec.string()},
             scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  // The folder: the recording's images, rig and clock (times.csv), no poses (a bag has none).
  const fs::path folder = scratch.path() / "folder";
  fs::create_directories(folder);
  fs::copy(rec / "left", folder / "left");
  fs::copy(rec / "right", folder / "right");
  fs::copy_file(rec / "rig.yaml", folder / "rig.yaml");
  std::string times = "frame,timestamp_ns\n";
  for (int k = 0; k < kFrames; ++k)
    times += std::to_string(k) + "," + std::to_string(kT0 + k * kPeriod) + "\n";
  writeText((folder / "times.csv").string(), times);
  // The bag: the same images, stamped with the same clock.
  const std::string bag = (scratch.path() / "run.bag").string();
  {
    std::string why;
    auto w = BagWriter::create(bag, &why);
    ASSERT_TRUE(w) << why;
    for (int k = 0; k < kFrames; ++k)
      for (int cam = 0; cam < 2; ++cam) {
        const cv::Mat image = cv::imread((rec / (cam ? "right" : "left") / frameName(k)).string(),
                                         cv::IMREAD_UNCHANGED);
        ASSERT_EQ(image.type(), CV_8UC1);
        ASSERT_TRUE(w->writeImage("/cam" + std::to_string(cam) + "/image_raw", kT0 + k * kPeriod,
                                  "cam" + std::to_string(cam), image, "mono8", &why))
            << why;
      }
    ASSERT_TRUE(w->close(&why)) << why;
  }
  const std::string rig = (rec / "rig.yaml").string(), noise = (rec / "noise.yaml").string();
  const std::string out_folder = scratch / "out_folder", out_bag = scratch / "out_bag";
  // The same shared errors for both (the folder's copied rig.yaml, away from its recording,
  // would get the stated default; the recording's own rig declares itself exact).
  c = runNbv({"replay", folder.string(), "--noise", noise, "--out", out_folder, "--step-mm", "2",
              "--calibration-sd", "default"},
             scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  c = runNbv({"replay", bag, "--rig", rig, "--noise", noise, "--out", out_bag, "--step-mm", "2",
              "--calibration-sd", "default"},
             scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const std::string a = readText(out_folder + "/observations.csv");
  const std::string b = readText(out_bag + "/observations.csv");
  ASSERT_GT(a.size(), 100u);
  EXPECT_EQ(a, b) << "observations.csv differs between the folder and the bag";
  EXPECT_EQ(readText(out_folder + "/trajectory.csv"), readText(out_bag + "/trajectory.csv"));
  const auto sf = readJson(out_folder + "/summary.json");
  const auto sb = readJson(out_bag + "/summary.json");
  EXPECT_EQ(sb["layout"], "rosbag");
  EXPECT_EQ(sb["frames"], kFrames);
  EXPECT_EQ(sb["frames_skipped"], 0);
  // Frames per second, in one run each (printed for the record; the bag's images need no PNG
  // decoding).
  std::printf("replay fps: folder %.2f, bag %.2f\n", sf["frames_per_second"].get<double>(),
              sb["frames_per_second"].get<double>());
  // Topics the defaults cannot choose: refused, naming the options and the topics.
  c = runNbv(
      {"replay", bag, "--rig", rig, "--left", "/cam9/image_raw", "--out", scratch / "out_bad"},
      scratch.path());
  EXPECT_NE(c.exit_code, 0);
  EXPECT_NE(c.err.find("'/cam9/image_raw' is not an image topic"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("/cam0/image_raw (sensor_msgs/Image, 12 messages)"), std::string::npos)
      << c.err;
}

TEST(RosBagReplay, RunRecordsABagWhosePosesReplay) {
  if (!rosbagSupported()) GTEST_SKIP() << "nbv built without ROS 1 bag support";
  TempDir scratch;
  const std::string bag = scratch / "rec.bag", live = scratch / "live";
  CommandResult c = runNbv({"run", "--scene", nbv::test::defaultScenePath(), "--steps", "4",
                            "--step-mm", "2", "--out", live, "--record", bag},
                           scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  EXPECT_TRUE(fs::is_regular_file(bag));
  EXPECT_FALSE(fs::exists(bag + ".frames")) << "the temporary folder is removed";
  const std::string out = scratch / "out";
  EXPECT_TRUE(fs::is_regular_file(scratch / "rec.targets.csv"));
  EXPECT_TRUE(fs::is_regular_file(scratch / "rec.noise.yaml"));
  // The ideal world considers no shared error: the bag declares itself exact.
  EXPECT_FALSE(fs::exists(scratch / "rec.calibration_sd.yaml"));
  EXPECT_FALSE(fs::exists(scratch / "rec.odometry.yaml"));
  // No option needed: the poses topic /nbv/rig_pose, the truth and the noise model beside the bag.
  c = runNbv({"replay", bag, "--out", out, "--step-mm", "2"}, scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const auto s = readJson(out + "/summary.json");
  EXPECT_EQ(
      s["detector_noise"]["source"].get<std::string>().find("rec.noise.yaml") != std::string::npos,
      true)
      << s["detector_noise"];
  EXPECT_FALSE(s.contains("shared_errors")) << s["shared_errors"];
  const auto ls = readJson(live + "/summary.json");
  for (const auto& [id, t] : ls["targets"].items()) {
    ASSERT_TRUE(s["targets"].contains(id)) << id;
    EXPECT_TRUE(s["targets"][id].contains("error_m")) << "the truth beside the bag is read";
  }
  // The detector-noise study reads the bag as a sequence with poses and truth (4 frames are too
  // few for its fit: it gets as far as that).
  c = runNbv({"detector-noise", "--sequence", bag, "--out", scratch / "noise.yaml"},
             scratch.path());
  EXPECT_EQ(c.err.find("needs poses.csv and targets.csv"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("too few residual series"), std::string::npos) << c.err;
  // The run's poses come back from the bag's PoseStamped, frame by frame.
  const Table a = readTable(live + "/trajectory.csv"), b = readTable(out + "/trajectory.csv");
  ASSERT_EQ(a.rows.size(), 4u);
  ASSERT_EQ(b.rows.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    for (const char* k : {"x", "y", "theta"}) EXPECT_NEAR(a.num(i, k), b.num(i, k), 1e-12) << k;
}

// A realistic run recorded as a bag: the shared errors it considered go beside the bag
// (RUN.calibration_sd.yaml, RUN.odometry.yaml), and its replay gives the run's estimates and
// covariances (the poses come back through the bag's PoseStamped, to about 1e-12).
TEST(RosBagReplay, ARealisticBagRecordingReplaysToTheRunsCovariances) {
  if (!rosbagSupported()) GTEST_SKIP() << "nbv built without ROS 1 bag support";
  TempDir scratch;
  const std::string bag = scratch / "rec.bag", live = scratch / "live", out = scratch / "out";
  CommandResult c = runNbv(
      {"run", "--steps", "12", "--world", "realistic", "--quiet", "--out", live, "--record", bag},
      scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  EXPECT_TRUE(fs::is_regular_file(scratch / "rec.calibration_sd.yaml"));
  EXPECT_TRUE(fs::is_regular_file(scratch / "rec.odometry.yaml"));
  c = runNbv({"replay", bag, "--quiet", "--out", out}, scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  EXPECT_EQ(readJson(out + "/summary.json")["shared_errors"]["calibration_sd"],
            readJson(live + "/summary.json")["shared_errors"]["calibration_sd"]);
  const Table a = readTable(live + "/observations.csv"), b = readTable(out + "/observations.csv");
  ASSERT_EQ(a.rows.size(), b.rows.size());
  ASSERT_GT(a.rows.size(), 20u);
  for (std::size_t i = 0; i < a.rows.size(); ++i)
    for (const char* k : {"est_x", "est_y", "cov_xx", "cov_xy", "cov_yy"})
      EXPECT_NEAR(a.num(i, k), b.num(i, k), 1e-9 * std::abs(a.num(i, k)) + 1e-15)
          << "row " << i << " " << k;
}

}  // namespace
}  // namespace nbv::replay_test
