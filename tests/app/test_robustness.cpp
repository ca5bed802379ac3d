// End-to-end robustness of the long commands: SIGTERM stops them cleanly with their outputs
// written (summary.json "stopped_early": true, simulate's finished trials mergeable), a
// file-size limit (the stand-in for a full disk) never ends in exit 0 or a half file under a
// final name, absurd options are refused, and runs that see nothing say so with exit code 3.
#include <fcntl.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fstream>

#include <chrono>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "app/cli_fixture.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv_test/data.hpp"

namespace nbv {
namespace {
namespace fs = std::filesystem;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::spawnNbv;
using nbv::testing::TempDir;

constexpr int kInterrupted = 130, kNoDetection = 3;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// Waits until `ready()` or 60 s, then sends SIGTERM and returns the exit code (-1 if killed).
template <class F>
int terminateWhen(pid_t pid, F ready) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!ready() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::size_t lineCount(const std::string& path) {
  const std::string text = readText(path);
  return static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n'));
}

nlohmann::json readJson(const std::string& path) {
  return nlohmann::json::parse(readText(path), nullptr, false);
}

/// A 320x240 rig (70 deg field of view): small frames keep the end-to-end runs short.
std::string writeSmallRig(const TempDir& tmp) {
  RigFile rf;
  rf.rig.image_width = 320;
  rf.rig.image_height = 240;
  rf.rig.focal_px = 228.5;
  rf.rig.cx = 160;
  rf.rig.cy = 120;
  rf.rig.baseline_m = 0.05;
  std::string why;
  EXPECT_TRUE(saveRigFile(tmp / "rig.yaml", rf, &why)) << why;
  return tmp / "rig.yaml";
}

TEST(Interrupt, SigtermStopsRunWithSummaryStoppedEarly) {
  TempDir tmp;
  const std::string out = tmp / "run";
  const pid_t pid =
      spawnNbv({"run", "--rig", writeSmallRig(tmp), "--steps", "100000", "--out", out}, tmp);
  const int code = terminateWhen(pid, [&] { return lineCount(out + "/trajectory.csv") > 5; });
  EXPECT_EQ(code, kInterrupted) << readText(tmp / "bg_stderr.txt");
  const auto summary = readJson(out + "/summary.json");
  ASSERT_FALSE(summary.is_discarded()) << readText(out + "/summary.json");
  EXPECT_EQ(summary["stopped_early"], true);
  EXPECT_GT(summary["frames"].get<int>(), 0);
}

TEST(Interrupt, SigtermStopsReplayWithSummaryStoppedEarly) {
  TempDir tmp;
  // A long sequence of small blank-ish frames: 400 copies of one rendered pair.
  const std::string seq = tmp / "seq";
  const auto rec = runNbv(
      "run --rig " + writeSmallRig(tmp) + " --steps 2 --record " + seq + " --out " + (tmp / "rec"),
      tmp);
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  for (int k = 2; k <= 400; ++k)
    for (const char* eye : {"left", "right"})
      fs::copy_file(seq + "/" + eye + "/000000.png", seq + "/" + eye + "/" + frameFileName(k));
  // Every frame at the pose of frame 0 (the second line of poses.csv, without its frame number).
  std::istringstream lines(readText(seq + "/poses.csv"));
  std::string header, row0;
  std::getline(lines, header);
  std::getline(lines, row0);
  std::string poses = header + "\n";
  for (int k = 0; k <= 400; ++k) poses += std::to_string(k) + row0.substr(row0.find(',')) + "\n";
  std::ofstream(seq + "/poses.csv") << poses;
  const std::string out = tmp / "replay";
  const pid_t pid = spawnNbv({"replay", seq, "--out", out}, tmp);
  const int code = terminateWhen(pid, [&] { return lineCount(out + "/trajectory.csv") > 5; });
  EXPECT_EQ(code, kInterrupted) << readText(tmp / "bg_stderr.txt");
  const auto summary = readJson(out + "/summary.json");
  ASSERT_FALSE(summary.is_discarded()) << readText(out + "/summary.json");
  EXPECT_EQ(summary["stopped_early"], true);
}

TEST(Interrupt, SigtermStopsCalibrateWithoutARigFile) {
  TempDir tmp;
  const std::string set = tmp / "set", rig = tmp / "rig.yaml";
  const auto boards = runNbv("render-board --views 3 --seed 4 --out " + set, tmp);
  ASSERT_EQ(boards.exit_code, 0) << boards.err;
  // 300 pairs (copies of the three), so that the board detection is still running when the
  // signal comes.
  std::vector<std::string> lefts;
  for (const auto& e : fs::directory_iterator(set))
    if (e.path().filename().string().rfind("left_", 0) == 0) lefts.push_back(e.path().string());
  ASSERT_EQ(lefts.size(), 3u);
  for (int k = 0; k < 300; ++k) {
    const std::string l = lefts[k % 3], r = set + "/right_" + l.substr(l.rfind("left_") + 5);
    fs::copy_file(l, set + "/left_c" + std::to_string(1000 + k) + ".png");
    fs::copy_file(r, set + "/right_c" + std::to_string(1000 + k) + ".png");
  }
  const pid_t pid = spawnNbv(
      {"calibrate", "--left", set + "/left_*.png", "--right", set + "/right_*.png", "--out", rig},
      tmp);
  const int code = terminateWhen(
      pid, [&] { return readText(tmp / "bg_stderr.txt").find("pair 3/") != std::string::npos; });
  const std::string err = readText(tmp / "bg_stderr.txt");
  EXPECT_EQ(code, kInterrupted) << err;
  EXPECT_NE(err.find("interrupted after detecting the board in"), std::string::npos) << err;
  EXPECT_NE(err.find("no rig file written"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(rig));
}

TEST(Interrupt, SigtermStopsSimulateWithTrialsThatMergeWithTheRest) {
  TempDir tmp;
  const std::string a = tmp / "a", b = tmp / "b", merged = tmp / "m";
  const pid_t pid = spawnNbv({"simulate", "--trials", "5000", "--iterations", "300", "--threads",
                              "1", "--seed", "5", "--out", a},
                             tmp);
  const int code = terminateWhen(
      pid, [&] { return readText(tmp / "bg_stderr.txt").find("trials,") != std::string::npos; });
  EXPECT_EQ(code, kInterrupted) << readText(tmp / "bg_stderr.txt");
  const auto summary = readJson(a + "/summary.json");
  ASSERT_FALSE(summary.is_discarded()) << readText(tmp / "bg_stderr.txt");
  EXPECT_EQ(summary["stopped_early"], true);
  const int done = summary["trials_run"].get<int>();
  ASSERT_GT(done, 0);
  ASSERT_LT(done, 5000);
  const auto rest =
      runNbv("simulate --trials 2 --iterations 300 --threads 1 --seed 5 --first-trial " +
                 std::to_string(done) + " --out " + b,
             tmp);
  ASSERT_EQ(rest.exit_code, 0) << rest.err;
  const auto m = runNbv("simulate --merge " + a + " " + b + " --out " + merged, tmp);
  EXPECT_EQ(m.exit_code, 0) << m.err;
  const auto ms = readJson(merged + "/summary.json");
  ASSERT_FALSE(ms.is_discarded());
  EXPECT_EQ(ms["trials_run"].get<int>(), done + 2);
}

// --- full disk (file-size limit) ---------------------------------------------------------------

/// Runs `nbv args` under `ulimit -f blocks` (1 KiB blocks).
nbv::testing::CommandResult runLimited(int blocks, const std::string& args, const TempDir& tmp) {
  const std::string cmd = std::string("sh -c \"ulimit -f ") + std::to_string(blocks) + "; '" +
                          NBV_BINARY + "' " + args + "\" >'" + (tmp / "stdout.txt") + "' 2>'" +
                          (tmp / "stderr.txt") + "' </dev/null";
  const int status = std::system(cmd.c_str());
  nbv::testing::CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = readText(tmp / "stdout.txt");
  r.err = readText(tmp / "stderr.txt");
  return r;
}

TEST(FullDisk, SceneOutFailsNamingTheFileAndLeavesNoFile) {
  TempDir tmp;
  const auto r = runLimited(1, "scene --random --targets 4 --out " + (tmp / "s.yaml"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, tmp / "s.yaml" + ": write failed")) << r.err;
  EXPECT_FALSE(contains(r.out, "wrote"));
  EXPECT_FALSE(fs::exists(tmp / "s.yaml"));
}

TEST(FullDisk, RunFailsAndLeavesNoHalfFileUnderAFinalName) {
  TempDir tmp;
  const std::string out = tmp / "run";
  const auto r =
      runLimited(8, "run --rig " + writeSmallRig(tmp) + " --steps 400 --out " + out, tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(contains(r.err, "write failed")) << r.err;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().string();
    EXPECT_FALSE(contains(name, ".part")) << name;
    const std::string text = readText(name);
    EXPECT_FALSE(text.empty()) << name;
    if (e.path().extension() == ".csv") {
      EXPECT_EQ(text.back(), '\n') << name;
    }
    if (e.path().extension() == ".json") {
      EXPECT_FALSE(readJson(name).is_discarded()) << name;
    }
  }
}

TEST(FullDisk, SimulateFailsNamingTheFileAndLeavesNoHalfFile) {
  TempDir tmp;
  const std::string out = tmp / "sim";
  const auto r = runLimited(4, "simulate --trials 2 --iterations 300 --out " + out, tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "write failed")) << r.err;
  for (const auto& e : fs::recursive_directory_iterator(out)) {
    if (!e.is_regular_file()) continue;
    EXPECT_FALSE(contains(e.path().string(), ".part")) << e.path();
    EXPECT_FALSE(readText(e.path().string()).empty()) << e.path();
  }
}

// --- absurd options and runs that see nothing ------------------------------------------------

TEST(Bounds, SimulateRefusesTrialIndexOverflowTooManyTargetsAndHugeSteps) {
  TempDir tmp;
  auto r = runNbv("simulate --trials 2 --first-trial 2147483647 --out " + (tmp / "a"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "first trial (--first-trial) + the number of trials (--trials)"))
      << r.err;
  r = runNbv("simulate --trials 1 --targets 1000 --out " + (tmp / "b"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "targets (--targets) must be at most")) << r.err;
  r = runNbv("simulate --trials 1 --step-mm 1e6 --out " + (tmp / "c"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "the step (--step-mm)")) << r.err;
  EXPECT_TRUE(contains(r.err, "is larger than the scene")) << r.err;
  r = runNbv("simulate --trials 1 --rho inf --out " + (tmp / "d"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "rho must be finite")) << r.err;
}

TEST(Bounds, RunRefusesInfiniteRho) {
  TempDir tmp;
  const auto r = runNbv("run --rho inf --steps 2 --out " + (tmp / "r"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "rho must be finite")) << r.err;
}

TEST(Bounds, RenderBoardRefusesACanvasTooLargeToAllocate) {
  TempDir tmp;
  RigFile rf;
  rf.rig.image_width = 16384;
  rf.rig.image_height = 16384;
  rf.rig.focal_px = 9000;
  rf.rig.cx = 8192;
  rf.rig.cy = 8192;
  std::string why;
  ASSERT_TRUE(saveRigFile(tmp / "big.yaml", rf, &why)) << why;
  const auto r = runNbv("render-board --rig " + (tmp / "big.yaml") + " --out " + (tmp / "b"), tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "lower --supersample")) << r.err;
}

TEST(NoDetection, ReplayOfASequenceWithoutTagsWarnsWithExitCode3) {
  TempDir tmp;
  RigFile rf;
  rf.rig.image_width = 64;
  rf.rig.image_height = 48;
  rf.rig.focal_px = 45;
  rf.rig.cx = 32;
  rf.rig.cy = 24;
  std::string why;
  auto w = SequenceWriter::create(tmp / "seq", rf, nullptr, &why);
  ASSERT_TRUE(w) << why;
  // 16-bit frames: also converted (with a note) before detection.
  const cv::Mat blank(48, 64, CV_16UC1, cv::Scalar(30000));
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(w->write(k, blank, blank, Pose2{}, &why)) << why;
  const auto r = runNbv("replay " + (tmp / "seq") + " --out " + (tmp / "o"), tmp);
  EXPECT_EQ(r.exit_code, kNoDetection) << r.err;
  EXPECT_TRUE(contains(r.err, "no tag detected in any of the 3 frames")) << r.err;
  EXPECT_TRUE(contains(r.err, "16-bit grey converted to 8-bit grey")) << r.err;
  const auto summary = readJson(tmp / "o/summary.json");
  ASSERT_FALSE(summary.is_discarded());
  EXPECT_EQ(summary["image_conversion"], "16-bit grey converted to 8-bit grey");
  EXPECT_EQ(summary["frames_with_detections"], 0);
}

TEST(NoDetection, RunOnASceneWithNoVisibleTagWarns) {
  TempDir tmp;
  std::string scene = readText(nbv::test::defaultScenePath());
  // Put every tag behind the camera (the start is at x = -1.5 facing east).
  for (const char* x : {"x: -0.45", "x: 0.20", "x: 0.60", "x: -0.10"}) {
    const std::size_t at = scene.find(x);
    ASSERT_NE(at, std::string::npos) << x;
    scene.replace(at, std::string(x).size(), "x: -4");
  }
  std::ofstream(tmp / "s.yaml") << scene;
  const auto r = runNbv("run --scene " + (tmp / "s.yaml") + " --rig " + writeSmallRig(tmp) +
                            " --steps 3 --out " + (tmp / "o"),
                        tmp);
  EXPECT_EQ(r.exit_code, kNoDetection) << r.err;
  EXPECT_TRUE(contains(r.err, "no tag is in both cameras' field of view from the start pose"))
      << r.err;
  EXPECT_TRUE(contains(r.err, "no tag detected in any of the 3 frames")) << r.err;
}

}  // namespace
}  // namespace nbv
