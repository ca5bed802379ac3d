// End-to-end robustness of the long commands: SIGTERM stops them cleanly with their outputs
// written (summary.json "stopped_early": true, simulate's finished trials mergeable), a
// file-size limit (the stand-in for a full disk) never ends in exit 0 or a half file under a
// final name, absurd options are refused, and runs that see nothing say so with exit code 3.
#include <fcntl.h>
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>
#include <fstream>

#include <chrono>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <thread>
#include <vector>

#include "app/cli_fixture.hpp"
#include "nbv/io/observation_log.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/png_header.hpp"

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
  // The outputs are written into a temporary sibling until the end (issue 32): the first
  // progress line says the frames are running.
  const int code = terminateWhen(
      pid, [&] { return readText(tmp / "bg_stderr.txt").find("frame 1/") != std::string::npos; });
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
  // The outputs are written into a temporary sibling until the end (issue 32): watch it.
  const int code = terminateWhen(pid, [&] {
    for (const auto& e : fs::directory_iterator(tmp.path()))
      if (e.path().filename().string().rfind(".replay.tmp-", 0) == 0)
        return lineCount((e.path() / "trajectory.csv").string()) > 5;
    return false;
  });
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
  // 100 pairs (copies of the three; the most a calibration takes), so that the board detection
  // is still running when the signal comes.
  std::vector<std::string> lefts;
  for (const auto& e : fs::directory_iterator(set))
    if (e.path().filename().string().rfind("left_", 0) == 0) lefts.push_back(e.path().string());
  ASSERT_EQ(lefts.size(), 3u);
  for (int k = 0; k < 97; ++k) {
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

TEST(Interrupt, SigtermInsideOpenCvsCalibrationEndsCalibrateWithinASecond) {
  TempDir tmp;
  const std::string set = tmp / "set", rig = tmp / "rig.yaml";
  // A dense board (176 corners) in 100 pairs (the most a calibration takes): OpenCV's first
  // calibrateCamera alone then runs for seconds, polling no flag.
  const auto boards =
      runNbv("render-board --views 8 --cols 16 --rows 11 --square 0.012 --out " + set, tmp);
  ASSERT_EQ(boards.exit_code, 0) << boards.err;
  std::vector<std::string> args{"calibrate", "--cols", "16",    "--rows", "11",
                                "--square",  "0.012",  "--out", rig,      "--left"};
  for (int k = 0; k < 100; ++k) args.push_back(set + "/left_0" + std::to_string(k % 8) + ".png");
  args.push_back("--right");
  for (int k = 0; k < 100; ++k) args.push_back(set + "/right_0" + std::to_string(k % 8) + ".png");
  test::writeText(rig, "the previous rig file\n");
  const pid_t pid = spawnNbv(args, tmp);
  // The last pair's detection reported: the calibration proper has begun.
  const auto t0 = std::chrono::steady_clock::now();
  while (!contains(readText(tmp / "bg_stderr.txt"), "pair 100/100") &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const auto signalled = std::chrono::steady_clock::now();
  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  const double latency =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - signalled).count();
  const std::string err = readText(tmp / "bg_stderr.txt");
  ASSERT_TRUE(WIFEXITED(status)) << err;
  EXPECT_EQ(WEXITSTATUS(status), kInterrupted) << err;
  EXPECT_LT(latency, 1.0) << "the signal waited for OpenCV's calibration to end\n" << err;
  EXPECT_TRUE(contains(err, "interrupted during the calibration; no rig file written")) << err;
  EXPECT_EQ(readText(rig), "the previous rig file\n");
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
  // The output folder is moved into place only when complete (issue 32): a failed run leaves
  // none, nor its temporary.
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::recursive_directory_iterator(tmp.path())) {
    EXPECT_FALSE(contains(e.path().filename().string(), ".run.tmp-")) << e.path();
    if (!e.is_regular_file() || e.path().parent_path() == tmp.path()) continue;  // inputs, logs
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
  EXPECT_FALSE(fs::exists(out)) << "moved into place only when complete";
  for (const auto& e : fs::recursive_directory_iterator(tmp.path())) {
    EXPECT_FALSE(contains(e.path().filename().string(), ".sim.tmp-")) << e.path();
    EXPECT_FALSE(contains(e.path().string(), ".part")) << e.path();
  }
}

// --- absurd options and runs that see nothing ------------------------------------------------

TEST(Bounds, SimulateRefusesTrialIndexOverflowTooManyTargetsAndHugeSteps) {
  TempDir tmp;
  auto r = runNbv("simulate --trials 2 --first-trial 2147483647 --out " + (tmp / "a"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(
      contains(r.err, "--first-trial: must be an integer in [0, 1000000000], got 2147483647"))
      << r.err;
  r = runNbv("simulate --trials 1 --targets 1000 --out " + (tmp / "b"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--targets: must be an integer in [1, 200], got 1000")) << r.err;
  r = runNbv("simulate --trials 1 --step-mm 1e6 --out " + (tmp / "c"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--step-mm: must be in (0, 1000], got 1e6")) << r.err;
  r = runNbv("simulate --trials 1 --rho inf --out " + (tmp / "d"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--rho: must be in [0, 1], got inf")) << r.err;
}

TEST(Bounds, RunRefusesInfiniteRho) {
  TempDir tmp;
  const auto r = runNbv("run --rho inf --steps 2 --out " + (tmp / "r"), tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_TRUE(contains(r.err, "--rho: must be in [0, 1], got inf")) << r.err;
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

// --- second round (issue 21): the size layer, outputs that destroy nothing, plausibility -------

/// A rig file of w x h px (70 deg field of view) at `name` in tmp.
std::string writeRig(const TempDir& tmp, const std::string& name, int w, int h) {
  RigFile rf;
  rf.rig.image_width = w;
  rf.rig.image_height = h;
  rf.rig.focal_px = 0.5 * w / std::tan(35.0 * kPi / 180.0);
  rf.rig.cx = 0.5 * w;
  rf.rig.cy = 0.5 * h;
  rf.rig.baseline_m = 0.05;
  std::string why;
  EXPECT_TRUE(saveRigFile(tmp / name, rf, &why)) << why;
  return tmp / name;
}

/// Every crash and bomb case must end with a clear message and at most 600 MB resident. (Its
/// time is not asserted: on a loaded machine the start of the process alone can take seconds;
/// lib/doc/robustness.md gives the CPU times measured.)
void expectSmall(const nbv::testing::CommandResult& r) {
  EXPECT_LT(r.max_rss_kb, 600 * 1024) << r.command;
}

/// A recorded 320x240 sequence of `frames` frames of the default scene (its targets.csv lists
/// the scene's tags).
std::string recordSequence(const TempDir& tmp, int frames) {
  const std::string seq = tmp / "seq";
  const auto rec = runNbv("run --rig " + writeSmallRig(tmp) + " --steps " + std::to_string(frames) +
                              " --record " + seq + " --out " + (tmp / "rec"),
                          tmp);
  EXPECT_EQ(rec.exit_code, 0) << rec.err;
  return seq;
}

/// An empty sequence folder SEQ = tmp/seq (left/, right/, a w x h rig.yaml) to put frames in.
std::string emptySequence(const TempDir& tmp, int w, int h) {
  const std::string seq = tmp / "seq";
  fs::create_directories(seq + "/left");
  fs::create_directories(seq + "/right");
  fs::copy_file(writeRig(tmp, "rig.yaml", w, h), seq + "/rig.yaml");
  return seq;
}

TEST(TinyImages, ReplayOfOnePixelFramesSkipsThemFromTheHeader) {
  TempDir tmp;
  const std::string seq = emptySequence(tmp, 64, 48);
  for (int side : {1, 2})
    for (const char* eye : {"left", "right"})
      ASSERT_TRUE(cv::imwrite(seq + "/" + eye + "/" + frameFileName(side),
                              cv::Mat(side, side, CV_8UC1, cv::Scalar(128))));
  const auto r = runNbv({"replay", seq, "--out", tmp / "o"}, tmp.path());
  expectSmall(r);
  EXPECT_EQ(r.exit_code, 1) << r.err;  // no usable frame; not a crash
  EXPECT_TRUE(contains(r.err, "is 1x1 but the rig says 64x48")) << r.err;
  EXPECT_TRUE(contains(r.err, "is 2x2 but the rig says 64x48")) << r.err;
}

TEST(TinyImages, RunWithATwoPixelRigIsRefusedBeforeRendering) {
  TempDir tmp;
  for (int side : {1, 2}) {
    const auto r = runNbv("run --steps 1 --rig " + writeRig(tmp, "tiny.yaml", side, side) +
                              " --out " + (tmp / ("o" + std::to_string(side))),
                          tmp);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_TRUE(contains(r.err, "is below the minimum of 16 px per side")) << r.err;
  }
}

TEST(TinyImages, CalibrateOnAOnePixelPairNamesTheImage) {
  TempDir tmp;
  ASSERT_TRUE(cv::imwrite(tmp / "l.png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0))));
  ASSERT_TRUE(cv::imwrite(tmp / "r.png", cv::Mat(1, 1, CV_8UC1, cv::Scalar(0))));
  const auto r = runNbv("calibrate --board apriltag --left " + (tmp / "l.png") + " --right " +
                            (tmp / "r.png") + " --out " + (tmp / "rig.yaml"),
                        tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "l.png: image 1x1 px is below the minimum")) << r.err;
}

TEST(Decimate, RunAndReplayRefuseADecimationOutsideTheDocumentedRange) {
  TempDir tmp;
  for (const char* d : {"500", "1e5", "0.5"}) {
    const auto r =
        runNbv(std::string("run --steps 1 --decimate ") + d + " --out " + (tmp / "o"), tmp);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_TRUE(contains(r.err, std::string("--decimate: must be in [1, 8], got ") + d)) << r.err;
  }
  const auto r = runNbv("replay " + (tmp / "none") + " --decimate 500 --out " + (tmp / "o"), tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--decimate: must be in [1, 8]")) << r.err;
}

TEST(Decimate, ARigTooSmallForTheDecimationIsRefused) {
  TempDir tmp;
  // 64x48 at decimation 4 leaves 12 px rows: below the detector's minimum.
  const auto r = runNbv("run --steps 1 --decimate 4 --rig " + writeRig(tmp, "r.yaml", 64, 48) +
                            " --out " + (tmp / "o"),
                        tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "after decimation by 4")) << r.err;
}

TEST(PngBomb, ReplaySkipsAnOversizedFrameFromItsHeaderAlone) {
  TempDir tmp;
  const std::string seq = emptySequence(tmp, 64, 48);
  // 16384x16384 16-bit RGBA: 2 GiB decoded. A 2 MB padding makes it look like a real file.
  std::string bomb = nbv::test::pngHeaderBytes(16384, 16384, 16, 6, true);
  bomb.insert(33, std::string(2 << 20, '\0'));
  for (const char* eye : {"left", "right"}) std::ofstream(seq + "/" + eye + "/000000.png") << bomb;
  const auto r = runNbv({"replay", seq, "--out", tmp / "o"}, tmp.path());
  expectSmall(r);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "PNG image of 16384x16384 px")) << r.err;
  EXPECT_TRUE(contains(r.err, "at most 16777216 px")) << r.err;
}

TEST(FrameLimit, RunRefusesARigAboveTheFrameLimitBeforeRendering) {
  TempDir tmp;
  const auto r = runNbv(
      {"run", "--steps", "1", "--rig", writeRig(tmp, "big.yaml", 16384, 16384), "--out", tmp / "o"},
      tmp.path());
  expectSmall(r);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "larger than the detector takes")) << r.err;
}

TEST(NothingDestroyed, MergeIntoItsOwnSliceIsRefusedAndTheSliceKept) {
  TempDir tmp;
  const std::string slice = tmp / "slice";
  ASSERT_EQ(runNbv("simulate --trials 1 --iterations 50 --out " + slice, tmp).exit_code, 0);
  const auto before = readText(slice + "/trials/study.json");
  ASSERT_FALSE(before.empty());
  const auto r = runNbv("simulate --merge " + slice + " --out " + slice + " --force", tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "is (or holds) the input")) << r.err;
  EXPECT_EQ(readText(slice + "/trials/study.json"), before);
  EXPECT_TRUE(fs::exists(slice + "/summary.json"));
}

TEST(NothingDestroyed, RigOutRefusesAFifoAndASymlinkAndAnEmptyName) {
  TempDir tmp;
  const std::string rig = writeSmallRig(tmp);
  ASSERT_EQ(::mkfifo((tmp / "fifo").c_str(), 0600), 0);
  std::ofstream(tmp / "target.txt") << "keep me\n";
  fs::create_symlink(tmp / "target.txt", tmp / "link.yaml");
  for (const std::string name : {"fifo", "link.yaml"}) {
    const auto r = runNbv({"rig", rig, "--out", tmp / name}, tmp.path());
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_TRUE(contains(r.err, "nbv replaces only regular files")) << r.err;
    EXPECT_FALSE(contains(r.out, "wrote")) << r.out;
  }
  EXPECT_TRUE(fs::is_fifo(tmp / "fifo"));
  EXPECT_TRUE(fs::is_symlink(tmp / "link.yaml"));
  EXPECT_EQ(readText(tmp / "target.txt"), "keep me\n");
  auto r = runNbv({"rig", rig, "--out", ""}, tmp.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--out: an empty path")) << r.err;
  r = runNbv({"run", "--steps", "1", "--out", ""}, tmp.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--out: an empty path")) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "out"));
}

TEST(Plausibility, OwnRigFilesGetTheChecksOfOtherToolsFiles) {
  TempDir tmp;
  struct Case {
    const char* name;
    void (*edit)(StereoRig*);
    const char* says;
  } cases[] = {
      {"baseline", [](StereoRig* r) { r->baseline_m = 1e300; }, "baseline_m 1e+300 m is outside"},
      {"focal", [](StereoRig* r) { r->focal_px = 1e-300; }, "focal_px 1e-300 px gives"},
      {"cx", [](StereoRig* r) { r->cx = 5000; }, "principal point (cx, cy) = (5000, 120)"},
  };
  for (const Case& c : cases) {
    RigFile rf;
    rf.rig.image_width = 320;
    rf.rig.image_height = 240;
    rf.rig.focal_px = 228.5;
    rf.rig.cx = 160;
    rf.rig.cy = 120;
    c.edit(&rf.rig);
    std::string why;
    ASSERT_TRUE(saveRigFile(tmp / "rig.yaml", rf, &why)) << why;
    const auto r =
        runNbv("run --steps 1 --rig " + (tmp / "rig.yaml") + " --out " + (tmp / "o"), tmp);
    EXPECT_EQ(r.exit_code, 1) << c.name << ": " << r.err;
    EXPECT_TRUE(contains(r.err, c.says)) << c.name << ": " << r.err;
  }
}

TEST(Plausibility, AbsurdPosesAndTruthsAreErrorsNamingFileLineAndColumn) {
  TempDir tmp;
  const std::string seq = recordSequence(tmp, 2);
  const std::string poses = readText(seq + "/poses.csv");
  std::ofstream(seq + "/poses.csv") << "frame,x,y,theta\n0,1e200,0,0\n1,0,0,0\n";
  auto r = runNbv("replay " + seq + " --out " + (tmp / "o1"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "poses.csv:2")) << r.err;
  EXPECT_TRUE(contains(r.err, "1e200 m is outside the range")) << r.err;
  std::ofstream(seq + "/poses.csv") << poses;
  std::ofstream(seq + "/targets.csv") << "id,x,y\n0,1e308,0\n";
  r = runNbv("replay " + seq + " --out " + (tmp / "o2"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "targets.csv:2")) << r.err;
  EXPECT_TRUE(contains(r.err, "1e308 m is outside the range")) << r.err;
}

/// A detector noise file (nbv detector-noise's format) with the given per-eye mean biases.
std::string writeNoiseFile(const std::string& path, const std::string& left_mean_px,
                           const std::string& right_mean_px) {
  std::ofstream(path) << "%YAML:1.0\n---\nsigma_bias_px: 0.06\nphi_bias: 0.99\n"
                      << "left:\n  mean_px: " << left_mean_px
                      << "\n  sigma_ar_px: 0.05\n  phi: 0.9\n  sigma_white_px: 0.02\n"
                      << "right:\n  mean_px: " << right_mean_px
                      << "\n  sigma_ar_px: 0.05\n  phi: 0.9\n  sigma_white_px: 0.02\n";
  return path;
}

TEST(Plausibility, ANoiseFileWithAnAbsurdMeanIsRefused) {
  TempDir tmp;
  const std::string noise = writeNoiseFile(tmp / "noise.yaml", "1e300", "0");
  const auto r =
      runNbv("run --steps 1 --pixels subpixel --noise " + noise + " --out " + (tmp / "o"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;  // a file that cannot be used: exit class 1 (issue 32)
  EXPECT_TRUE(contains(r.err, "--noise " + noise)) << r.err;
  EXPECT_TRUE(contains(r.err, "mean_px, sigma_ar_px and sigma_white_px must be within 10 px"))
      << r.err;
}

TEST(Plausibility, RunStepOf1e9MmAndSimulateOnePixelImagesAreUsageErrors) {
  TempDir tmp;
  auto r = runNbv("run --steps 1 --step-mm 1e9 --out " + (tmp / "a"), tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--step-mm: must be in (0, 1000], got 1e9")) << r.err;
  r = runNbv("simulate --trials 1 --width 1 --height 1 --out " + (tmp / "c"), tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--width: must be an integer in [16, 16384], got 1")) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "c"));
}

TEST(EmptyResults, TargetsCsvIsGroundTruthNotAFilter) {
  TempDir tmp;
  const std::string seq = recordSequence(tmp, 2);
  std::ofstream(seq + "/targets.csv") << "id,x,y\n999,0,0\n";
  const auto r = runNbv("replay " + seq + " --out " + (tmp / "o"), tmp);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  const std::string obs = readText(tmp / "o/observations.csv");
  EXPECT_GT(std::count(obs.begin(), obs.end(), '\n'), 1) << obs;
  const auto summary = readJson(tmp / "o/summary.json");
  EXPECT_FALSE(contains(summary.dump(), "unknown_id")) << summary.dump();
}

TEST(EmptyResults, SwappedLeftAndRightFoldersWarnWithExitCode3) {
  TempDir tmp;
  const std::string seq = recordSequence(tmp, 2);
  fs::rename(seq + "/left", seq + "/tmp");
  fs::rename(seq + "/right", seq + "/left");
  fs::rename(seq + "/tmp", seq + "/right");
  const auto r = runNbv("replay " + seq + " --out " + (tmp / "o"), tmp);
  EXPECT_EQ(r.exit_code, kNoDetection) << r.err;
  EXPECT_TRUE(contains(r.err, "no tag was localized")) << r.err;
  EXPECT_TRUE(contains(r.err, "are the left and right images swapped?")) << r.err;
}

// "No silent garbage": a noise file whose biases (within the documented 10 px) remove more
// disparity than the tags have makes the driving subpixel fusion refuse every observation. Each
// row of observations.csv then has empty est_/cov_ fields (it had 0,0,0,0,0, a zero estimate
// and covariance written as if it were a result), the log reads back with no estimate, and
// summary.json reports no estimate of the driving fusion, only the other fusions' own.
TEST(NoSilentGarbage, ObservationsTheFusionRejectsHaveEmptyEstimatesNotZeros) {
  TempDir tmp;
  const std::string noise = writeNoiseFile(tmp / "noise.yaml", "8", "-8");
  const auto r = runNbv("run --rig " + writeSmallRig(tmp) +
                            " --steps 2 --fusion subpixel --pixels subpixel --noise " + noise +
                            " --out " + (tmp / "o"),
                        tmp);
  EXPECT_EQ(r.exit_code, kNoDetection) << r.err;
  EXPECT_TRUE(contains(r.err, "rejected_by_subpixel_fusion")) << r.err;
  std::string why;
  const auto rows = readObservationLog(tmp / "o/observations.csv", &why);
  ASSERT_TRUE(rows) << why;
  ASSERT_FALSE(rows->empty());
  for (const ObservationRow& o : *rows) {
    EXPECT_FALSE(o.estimate) << "line " << o.line;
    EXPECT_FALSE(o.covariance) << "line " << o.line;
  }
  std::istringstream text(readText(tmp / "o/observations.csv"));
  std::string line;
  std::getline(text, line);  // the header
  while (std::getline(text, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line + ",");
    for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
    ASSERT_GE(fields.size(), 14u) << line;
    for (std::size_t c = 9; c < 14; ++c) EXPECT_EQ(fields[c], "") << "column " << c << ": " << line;
  }
  const auto summary = readJson(tmp / "o/summary.json");
  EXPECT_EQ(summary["fusion_means"]["subpixel"]["rejected_observations"],
            static_cast<int>(rows->size()));
  EXPECT_EQ(summary["fusion_means"]["subpixel"]["targets_with_truth"], 0);
  EXPECT_TRUE(summary["mean_error_m"].is_null()) << summary.dump();
  for (const auto& [id, t] : summary["targets"].items()) {
    EXPECT_FALSE(t.contains("estimate")) << id << ": " << t.dump();
    EXPECT_FALSE(t["fusions"].contains("subpixel")) << id << ": " << t.dump();
    EXPECT_TRUE(t["fusions"].contains("kalman")) << id << ": " << t.dump();
  }
}

TEST(Merge, SlicesWithAGapAreRefusedNamingTheMissingTrials) {
  TempDir tmp;
  const std::string common = "simulate --trials 2 --iterations 50 --seed 3 ";
  ASSERT_EQ(runNbv(common + "--out " + (tmp / "a"), tmp).exit_code, 0);
  ASSERT_EQ(runNbv(common + "--first-trial 4 --out " + (tmp / "b"), tmp).exit_code, 0);
  const auto r =
      runNbv("simulate --merge " + (tmp / "a") + " " + (tmp / "b") + " --out " + (tmp / "m"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "trial(s) 2..3 are in none of the folders")) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "m/summary.json"));
}

TEST(ExitCodes, UsageErrorsNameTheOptionWithExitCode2) {
  TempDir tmp;
  struct Case {
    std::string args, says;
  } cases[] = {
      {"run --steps 1 --detector-threads 100000",
       "--detector-threads: must be an integer in [1, 64], got 100000"},
      {"run --steps 1 --sigma-px 0", "--sigma-px: must be in (0, 10], got 0"},
      {"replay x --step-mm -1", "--step-mm: must be in (0, 1000], got -1"},
      {"detector-noise --paths 0", "--paths: must be an integer in [1, 10000], got 0"},
      {"detector-noise --threads 100000", "--threads: must be an integer in [1, 64]"},
      {"calibrate --left a.png --right b.png --min-views 0",
       "--min-views: must be an integer in [2, 1000000], got 0"},
  };
  for (const Case& c : cases) {
    const auto r = runNbv(c.args + " --out " + (tmp / "o"), tmp);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.err;
    EXPECT_TRUE(contains(r.err, c.says)) << c.args << ": " << r.err;
  }
}

TEST(Messages, AMissingInputIsBlamedNotTheOutputFolder) {
  TempDir tmp;
  auto r = runNbv("replay " + (tmp / "missing") + " --out " + (tmp / "o"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, tmp / "missing" + ": no such sequence folder")) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "o"));
  std::ofstream(tmp / "file") << "x\n";
  r = runNbv("run --steps 1 --out " + (tmp / "file"), tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, tmp / "file" + ": exists and is not a folder")) << r.err;
}

}  // namespace
}  // namespace nbv
