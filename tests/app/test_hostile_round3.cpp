// Hostile inputs, third round (issue 32): one test per defect class, end to end through the built
// executable. Merges trust no slice (indices, completeness, study.json values, the version that
// wrote it); outputs are atomic per folder (a refused command leaves the previous output, two
// writers of one folder are refused, the write probe follows no symlink); every image goes
// through one reader with its header checked whatever the name; memory is bounded before the
// work (decode tables, trials, calibration pairs, tags per scene); one rule for every command
// (empty values, exit class 1 for files, the bounds of --pose). Each case takes well under a few
// seconds: memory cases use small files that declare huge sizes.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <map>
#include <sstream>

#include "app/cli_fixture.hpp"
#include "nbv/detect/tag_family.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/scene/scene.hpp"
#include "nbv/viz/video.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/png_header.hpp"
#include "output_dir.hpp"

namespace nbv {
namespace {
namespace fs = std::filesystem;
using nbv::testing::readJson;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::spawnNbv;
using nbv::testing::TempDir;
using test::writeText;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

/// Every file under dir (relative path -> bytes): a folder's state, to compare before and after.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec))
    if (it->is_regular_file())
      files[it->path().lexically_relative(dir).string()] = readText(it->path().string());
  return files;
}

/// Two slices of a small point study (trials 0..1 and 2..3), made once for the merge tests.
class SliceFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("round3-slices");
    for (const auto& [name, first] : {std::pair<std::string, int>{"s0", 0}, {"s1", 2}}) {
      const auto r = runNbv({"simulate", "--trials", "2", "--first-trial", std::to_string(first),
                             "--iterations", "20", "--quiet", "--out", (*dir_) / name},
                            dir_->path());
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  /// A copy of slice `name` under a new name, for editing.
  std::string copySlice(const std::string& name, const std::string& as) {
    const fs::path to = dir_->path() / as;
    fs::remove_all(to);
    fs::copy((*dir_) / name, to, fs::copy_options::recursive);
    return to.string();
  }
  static std::string edit(const std::string& path, const std::string& from, const std::string& to) {
    std::string text = readText(path);
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << path << ": no " << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    writeText(path, text);
    return text;
  }
  test::CommandResult merge(const std::vector<std::string>& slices, const std::string& out,
                            bool force = true) {
    std::vector<std::string> args{"simulate", "--merge"};
    for (const auto& s : slices) args.push_back(s);
    args.insert(args.end(), {"--out", out});
    if (force) args.push_back("--force");
    return runNbv(args, dir_->path());
  }
  static TempDir* dir_;
};
TempDir* SliceFixture::dir_ = nullptr;

TEST_F(SliceFixture, NegativeOrHugeTargetIndexRefusedNamingFileAndLine) {
  for (const std::string index : {"-5", "2000000000"}) {
    const std::string s1 = copySlice("s1", "s1_index" + index);
    edit(s1 + "/trials/targets.csv", "\n2,0,", "\n2," + index + ",");
    const auto r = merge({(*dir_) / "s0", s1}, (*dir_) / "m_index");
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_TRUE(contains(r.err, "targets.csv:2")) << r.err;
    EXPECT_TRUE(contains(r.err, "target index " + index)) << r.err;
    EXPECT_LT(r.max_rss_kb, 600 * 1024) << "no allocation from the index";
    EXPECT_FALSE(fs::exists((*dir_) / "m_index"));
  }
}

TEST_F(SliceFixture, MissingRowsOrACutLastRowAreRefusedNotMergedAsZeros) {
  // Trial 3's rows gone from methods.csv.
  const std::string s1 = copySlice("s1", "s1_rows");
  std::string kept;
  std::istringstream in(readText(s1 + "/trials/methods.csv"));
  for (std::string line; std::getline(in, line);)
    if (line.rfind("3,", 0) != 0) kept += line + "\n";
  writeText(s1 + "/trials/methods.csv", kept);
  auto r = merge({(*dir_) / "s0", s1}, (*dir_) / "m_rows");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "methods.csv: no row for trial 3")) << r.err;
  // The last row cut short (no line end).
  const std::string s1c = copySlice("s1", "s1_cut");
  std::string text = readText(s1c + "/trials/methods.csv");
  writeText(s1c + "/trials/methods.csv", text.substr(0, text.size() - 5));
  r = merge({(*dir_) / "s0", s1c}, (*dir_) / "m_cut");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "methods.csv")) << r.err;
  // A trial's targets missing.
  const std::string s1t = copySlice("s1", "s1_targets");
  kept.clear();
  std::istringstream tin(readText(s1t + "/trials/targets.csv"));
  for (std::string line; std::getline(tin, line);)
    if (line.rfind("3,1,", 0) != 0) kept += line + "\n";
  writeText(s1t + "/trials/targets.csv", kept);
  r = merge({(*dir_) / "s0", s1t}, (*dir_) / "m_targets");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "trial 3 has 3 of its 4 targets")) << r.err;
}

TEST_F(SliceFixture, ASnapshotOrCheckpointShortOfATargetIsRefusedNotReadPastItsEnd) {
  // The fuzzer's finding: a snapshot listing fewer targets than the study has made Fig. 5 read
  // past its end. Each file loses the first row of target 3 of one trial (snapshots are kept
  // for trial 0 only, in slice s0); the merge names the file and writes nothing.
  struct Case {
    std::string slice, file, trial, where;
    std::size_t target_column;
  };
  for (const Case& c :
       {Case{"s0", "snapshots.csv", "0", "k ", 4}, Case{"s1", "estimates.csv", "3", "at ", 5}}) {
    const std::string dir = copySlice(c.slice, c.slice + "_short_" + c.file);
    std::string kept;
    bool dropped = false;
    std::istringstream in(readText(dir + "/" + c.file));
    for (std::string line; std::getline(in, line);) {
      std::vector<std::string> f;
      std::stringstream ls(line);
      for (std::string field; std::getline(ls, field, ',');) f.push_back(field);
      if (!dropped && f.size() > c.target_column && f[0] == c.trial && f[c.target_column] == "3") {
        dropped = true;
        continue;
      }
      kept += line + "\n";
    }
    ASSERT_TRUE(dropped) << c.file;
    writeText(dir + "/" + c.file, kept);
    const std::vector<std::string> slices = c.slice == "s0"
                                                ? std::vector<std::string>{dir, (*dir_) / "s1"}
                                                : std::vector<std::string>{(*dir_) / "s0", dir};
    const auto r = merge(slices, (*dir_) / "m_short");
    EXPECT_EQ(r.exit_code, 1) << c.file << ": " << r.err;
    EXPECT_TRUE(contains(r.err, c.file + ": trial " + c.trial)) << r.err;
    EXPECT_TRUE(contains(r.err, c.where)) << r.err;
    EXPECT_TRUE(contains(r.err, "has 3 of its 4 targets")) << r.err;
    EXPECT_FALSE(fs::exists((*dir_) / "m_short"));
  }
  // A target listed out of order.
  const std::string s0 = copySlice("s0", "s0_order");
  edit(s0 + "/snapshots.csv", "\n0,supremum,kalman,0,1,", "\n0,supremum,kalman,0,2,");
  const auto r = merge({s0, (*dir_) / "s1"}, (*dir_) / "m_order");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "snapshots.csv")) << r.err;
  EXPECT_TRUE(contains(r.err, "target 2 where target 1 comes next")) << r.err;
}

TEST_F(SliceFixture, StudyJsonValuesAreValidatedAsOnTheCommandLine) {
  // Each refusal names the file and the value at fault (grid_m 0 was blamed on the step and the
  // iterations, which divided by it).
  const std::vector<std::tuple<std::string, std::string, std::string>> edits{
      {"\"grid_m\": 0.001", "\"grid_m\": 0", "grid_m"},
      {"\"image_width\": 1024", "\"image_width\": -5", "-5x768"},
      {"\"targets\": 4", "\"targets\": 0", "targets"},
      // Numbers no int holds (nlohmann's conversion is undefined) and values of the wrong type.
      {"\"trials\": 2", "\"trials\": 1e300", "'trials' must be an integer"},
      {"\"iterations\": 20", "\"iterations\": 4294967296", "'iterations' must be an integer"},
      {"\"grid_m\": 0.001", "\"grid_m\": true", "'grid_m' must be a number"},
      {"\"wall_seconds\"", "\"wall_seconds\": \"long\", \"x\"", "wall_seconds"}};
  int k = 0;
  for (const auto& [from, to, named] : edits) {
    const std::string s1 = copySlice("s1", "s1_json" + std::to_string(k++));
    edit(s1 + "/trials/study.json", from, to);
    const auto r = merge({s1}, (*dir_) / "m_json");
    EXPECT_EQ(r.exit_code, 1) << to << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "trials/study.json")) << r.err;
    EXPECT_TRUE(contains(r.err, named)) << r.err;
  }
}

TEST_F(SliceFixture, TheVersionThatWroteASliceIsPartOfTheMergeKey) {
  const auto p = readJson((*dir_) / "s0/trials/study.json");
  ASSERT_TRUE(p.contains("nbv_version"));
  const std::string version = p["nbv_version"];
  const std::string s1 = copySlice("s1", "s1_version");
  edit(s1 + "/trials/study.json", "\"nbv_version\": \"" + version + "\"",
       "\"nbv_version\": \"" + version + "+other-build\"");
  const auto r = merge({(*dir_) / "s0", s1}, (*dir_) / "m_version");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, version + "+other-build")) << r.err;
  // The merged study says which version made it.
  const auto ok = merge({(*dir_) / "s0", (*dir_) / "s1"}, (*dir_) / "m_ok");
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_EQ(readJson((*dir_) / "m_ok/trials/study.json")["nbv_version"], version);
}

TEST_F(SliceFixture, ARefusedMergeWithForceLeavesThePreviousOutputAsItWas) {
  const std::string good = (*dir_) / "good";
  ASSERT_EQ(merge({(*dir_) / "s0", (*dir_) / "s1"}, good).exit_code, 0);
  const auto before = snapshot(good);
  ASSERT_GT(before.size(), 5u);
  const std::string other = (*dir_) / "s1_seed";
  const auto made = runNbv({"simulate", "--trials", "2", "--first-trial", "2", "--iterations", "20",
                            "--seed", "7", "--quiet", "--out", other},
                           dir_->path());
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const auto r = merge({(*dir_) / "s0", other}, good);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "parameters differ")) << r.err;
  EXPECT_EQ(snapshot(good), before) << "the last good result must stay";
  // No temporary or lock left next to it.
  for (const auto& e : fs::directory_iterator(dir_->path()))
    EXPECT_FALSE(contains(e.path().filename().string(), ".good.")) << e.path();
}

TEST_F(SliceFixture, AMergeIntoOneOfItsSlicesIsRefusedBeforeAnythingIsRemoved) {
  const std::string s0 = copySlice("s0", "s0_self");
  const auto before = snapshot(s0);
  const auto r = merge({s0}, s0);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(snapshot(s0), before);
}

TEST(HostileRound3, TwoWritersOfOneFolderTheSecondIsRefusedNamingTheHolder) {
  TempDir dir("round3-concurrent");
  const std::string out = dir / "conc";
  const pid_t first = spawnNbv({"simulate", "--trials", "400", "--iterations", "2000", "--threads",
                                "1", "--quiet", "--out", out},
                               dir);
  const fs::path lock = dir.path() / ".conc.nbv-lock";
  const auto t0 = std::chrono::steady_clock::now();
  while (!fs::exists(lock) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_TRUE(fs::exists(lock));
  const auto second = runNbv({"simulate", "--trials", "1", "--iterations", "5", "--seed", "2",
                              "--quiet", "--out", out, "--force"},
                             dir.path());
  EXPECT_EQ(second.exit_code, 1) << second.err;
  EXPECT_TRUE(contains(second.err, "another nbv (pid " + std::to_string(first) + ")"))
      << second.err;
  kill(first, SIGTERM);  // it writes what it has: one complete output of seed 1
  int status = 0;
  waitpid(first, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const int rc = WEXITSTATUS(status);
  EXPECT_TRUE(rc == 130 || rc == 0) << rc;
  if (fs::exists(out + "/trials/study.json")) {
    EXPECT_EQ(readJson(out + "/trials/study.json")["seed"], 1);
  }
  EXPECT_FALSE(fs::exists(lock)) << "the lock is released at the end";
}

TEST(HostileRound3, TheWriteProbeNeverFollowsASymlinkNorTouchesAnExistingFile) {
  TempDir dir("round3-probe");
  writeText(dir / "precious.txt", "precious bytes");
  fs::create_directories(dir.path() / "out");
  fs::create_symlink(dir.path() / "precious.txt", dir.path() / "out/.nbv-write-test");
  std::string why;
  EXPECT_TRUE(app::ensureWritableDir(dir / "out", &why)) << why;
  EXPECT_EQ(readText(dir / "precious.txt"), "precious bytes");
  EXPECT_TRUE(fs::is_symlink(dir.path() / "out/.nbv-write-test"));
  // Through a command writing there too (--force: the folder is not empty).
  const auto r = runNbv({"simulate", "--trials", "1", "--iterations", "5", "--quiet", "--out",
                         dir / "out", "--force"},
                        dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readText(dir / "precious.txt"), "precious bytes");
  EXPECT_TRUE(fs::is_symlink(dir.path() / "out/.nbv-write-test"));
}

TEST(HostileRound3, OutputFolderCommitsAtTheEndAndKeepsOtherFiles) {
  TempDir dir("round3-folder");
  const std::string out = dir / "o";
  writeText(out + "/notes.txt", "mine");
  writeText(out + "/summary.json", "old");
  {
    app::OutputFolder f;
    std::string why;
    EXPECT_EQ(f.open("--out", out, false, {"summary.json"}, &why), 2) << "not empty, no --force";
    ASSERT_EQ(f.open("--out", out, true, {"summary.json"}, &why), 0) << why;
    EXPECT_NE(f.path(), out);
    writeText(f.path() + "/summary.json", "new");
    EXPECT_EQ(readText(out + "/summary.json"), "old") << "nothing replaced before the commit";
    // A second writer of the same folder is refused while the first holds it.
    app::OutputFolder g;
    EXPECT_EQ(g.open("--out", out, true, {"summary.json"}, &why), 1);
    EXPECT_TRUE(contains(why, "another nbv")) << why;
    ASSERT_TRUE(f.commit(&why)) << why;
  }
  EXPECT_EQ(readText(out + "/summary.json"), "new");
  EXPECT_EQ(readText(out + "/notes.txt"), "mine");
  {  // Not committed (an error): the temporary goes, the folder stays.
    app::OutputFolder f;
    std::string why;
    ASSERT_EQ(f.open("--out", out, true, {"summary.json"}, &why), 0) << why;
    writeText(f.path() + "/summary.json", "half");
  }
  EXPECT_EQ(readText(out + "/summary.json"), "new");
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u) << "no temporary or lock file left";
}

TEST(HostileRound3, ImagesAreCheckedFromTheirHeaderWhateverTheirName) {
  TempDir dir("round3-images");
  const std::string bomb = dir / "bomb.tif";
  writeText(bomb, test::pngHeaderBytes(16384, 16384, 8, 0));
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"detect", "--mono", bomb},
        std::vector<std::string>{"calibrate", "--left", bomb, bomb, "--right", bomb, bomb,
                                 "--board", "chessboard", "--out", dir / "r.yaml", "--quiet"}}) {
    const auto r = runNbv(args, dir.path());
    EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "bomb.tif: ")) << r.err;
    EXPECT_TRUE(contains(r.err, "PNG image of 16384x16384 px")) << r.err;
    EXPECT_LT(r.max_rss_kb, 600 * 1024);
  }
  // A JPEG header declaring 20000 x 20000 (SOF0) named .png.
  std::string jpeg("\xFF\xD8\xFF\xC0\x00\x11\x08\x4E\x20\x4E\x20\x03", 12);
  jpeg += std::string(16, '\0');
  writeText(dir / "big.png", jpeg);
  const auto r = runNbv({"detect", "--mono", dir / "big.png"}, dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "JPEG image of 20000x20000 px")) << r.err;
}

TEST(HostileRound3, CalibrateRefusesTooManyPairsAndChecksItsOutputFirst) {
  TempDir dir("round3-calibrate");
  cv::Mat img(32, 32, CV_8UC1, cv::Scalar(128));
  std::vector<std::string> args{"calibrate", "--left"};
  for (int i = 0; i < 101; ++i) {
    const std::string p = dir / ("l" + std::to_string(i) + ".png");
    cv::imwrite(p, img);
    args.push_back(p);
  }
  args.push_back("--right");
  for (int i = 0; i < 101; ++i) args.push_back(dir / ("l" + std::to_string(i) + ".png"));
  args.insert(args.end(), {"--board", "chessboard", "--out", dir / "r.yaml", "--quiet"});
  auto r = runNbv(args, dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "101 pairs given; a calibration takes at most 100")) << r.err;
  // An --out that cannot be written is found before the work.
  writeText(dir / "file", "x");
  r = runNbv({"calibrate", "--left", dir / "l0.png", dir / "l1.png", "--right", dir / "l0.png",
              dir / "l1.png", "--board", "chessboard", "--out", dir / "file/r.yaml", "--quiet"},
             dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--out")) << r.err;
  EXPECT_FALSE(contains(r.err, "no board found")) << "checked before the calibration: " << r.err;
}

TEST(HostileRound3, KalibrTargetGoesThroughTheOneYamlReaderAndTagSizesRange) {
  TempDir dir("round3-kalibr");
  const std::string good =
      "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n";
  writeText(dir / "two_docs.yaml", good + "---\n" + good);
  writeText(dir / "big.yaml", good + "# " + std::string(9u << 20, 'x') + "\n");
  std::string size30 = good;
  size30.replace(size30.find("tagSize: 0.088"), 14, "tagSize: 30");
  writeText(dir / "size30.yaml", size30);
  writeText(dir / "img.png", "");
  for (const auto& [file, message] : std::vector<std::pair<std::string, std::string>>{
           {"two_docs.yaml", "a second YAML document"},
           {"big.yaml", "larger than 8 MiB"},
           {"size30.yaml", "tagSize must be at most 10 m"}}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r =
        runNbv({"calibrate", "--left", dir / "img.png", "--right", dir / "img.png", "--board",
                "aprilgrid", "--target", dir / file, "--out", dir / "r.yaml", "--quiet"},
               dir.path());
    EXPECT_EQ(r.exit_code, 1) << file << ": " << r.err;
    EXPECT_TRUE(contains(r.err, message)) << file << ": " << r.err;
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
  }
}

TEST(HostileRound3, MemoryIsBoundedBeforeTheWork) {
  TempDir dir("round3-memory");
  // A decode table of gigabytes (a documented family at --max-hamming 2): a usage error.
  cv::imwrite(dir / "img.png", cv::Mat(64, 64, CV_8UC1, cv::Scalar(200)));
  auto r = runNbv(
      {"detect", "--mono", dir / "img.png", "--family", "tagStandard52h13", "--max-hamming", "2"},
      dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "--max-hamming")) << r.err;
  EXPECT_TRUE(contains(r.err, "tagStandard52h13")) << r.err;
  EXPECT_LT(r.max_rss_kb, 600 * 1024);
}

TEST(HostileRound3, SimulateStreamsItsTrialsMemoryDoesNotGrowWithTrials) {
  TempDir dir("round3-stream");
  // 50 times the trials: the finished trials go to the files, only the curves' sums stay (about
  // 5.5 kB a trial were held before: 43 MB more here).
  const auto peak = [&](int trials, const std::string& out) {
    const auto r = runNbv({"simulate", "--trials", std::to_string(trials), "--iterations", "10",
                           "--threads", "2", "--quiet", "--out", dir / out},
                          dir.path(), true);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(readJson(dir / (out + "/summary.json"))["trials_run"], trials);
    return r.max_rss_kb;
  };
  const long small = peak(160, "small"), large = peak(8000, "large");
  EXPECT_LT(large - small, 12 * 1024)
      << "peak RSS " << small << " kB for 160 trials, " << large << " kB for 8000";
  // The streamed files are those of a study written whole: --merge of the run (which reads every
  // trial back and writes them at once) gives the same bytes, timings aside.
  const auto m =
      runNbv({"simulate", "--merge", dir / "small", "--out", dir / "merged"}, dir.path());
  ASSERT_EQ(m.exit_code, 0) << m.err;
  for (const char* f :
       {"trials/targets.csv", "trials/errors.csv", "estimates.csv", "trajectories.csv",
        "snapshots.csv", "snapshot_sets.csv", "error_vs_distance.csv", "fig3_trajectories.png",
        "fig4_error_vs_distance.png", "fig5_ellipses.png", "fig5_cells.png"})
    EXPECT_EQ(readText(dir / (std::string("small/") + f)),
              readText(dir / (std::string("merged/") + f)))
        << f;
}

TEST(HostileRound3, ScenesWithTooManyTagsOrIdsOutsideTheFamilyAreRefusedBeforeAnyOutput) {
  TempDir dir("round3-scene");
  std::string text = readText(test::defaultScenePath());
  const auto tags = text.find("tags:");
  ASSERT_NE(tags, std::string::npos);
  std::string many = text.substr(0, tags) + "tags:\n";
  for (int i = 0; i < 257; ++i)
    many += "  - { id: " + std::to_string(i) + ", x: " + std::to_string(i) + ", y: 0.0 }\n";
  writeText(dir / "many.yaml", many);
  writeText(dir / "id587.yaml", text.substr(0, tags) + "tags:\n  - { id: 587, x: 0.0, y: 0.0 }\n");
  std::string size0 = text;
  size0.replace(size0.find("tag_size_m: 0.2"), 15, "tag_size_m: 0");
  writeText(dir / "size0.yaml", size0);
  for (const auto& [file, message] : std::vector<std::pair<std::string, std::string>>{
           {"many.yaml", "257 tags, more than the 256"},
           {"id587.yaml", "ids 0..586"},
           {"size0.yaml", "key 'tag_size_m' must be > 0"}}) {
    const auto r = runNbv(
        {"run", "--scene", dir / file, "--steps", "1", "--quiet", "--out", dir / ("run_" + file)},
        dir.path());
    EXPECT_EQ(r.exit_code, 1) << file << ": " << r.err;
    EXPECT_TRUE(contains(r.err, message)) << file << ": " << r.err;
    EXPECT_FALSE(fs::exists(dir / ("run_" + file))) << "no output before the scene is read";
  }
}

TEST(HostileRound3, OneRuleForEveryCommandEmptyValuesFilesPose) {
  TempDir dir("round3-rules");
  // An empty value is a usage error naming the option, never "not given".
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"run", "--scene", "", "--steps", "1", "--out", dir / "o1"},
        std::vector<std::string>{"run", "--rig", "", "--steps", "1", "--out", dir / "o2"},
        std::vector<std::string>{"render", "--scene", test::defaultScenePath(), "--pose", "",
                                 "--out", dir / "o3"},
        std::vector<std::string>{"study", "--scenes", "1", "--out", ""}}) {
    const auto r = runNbv(args, dir.path());
    EXPECT_EQ(r.exit_code, 2) << args[0] << " " << args[1] << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "empty")) << r.err;
  }
  // A file that cannot be read: exit 1 wherever its name came from.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"simulate", "--rig", dir / "nosuch.yaml", "--trials", "1", "--out",
                                 dir / "o4"},
        std::vector<std::string>{"detect", dir / "a.png", dir / "b.png", "--rig",
                                 dir / "nosuch.yaml"},
        std::vector<std::string>{"run", "--steps", "1", "--noise", dir / "nosuch.yaml", "--out",
                                 dir / "o5"}}) {
    const auto r = runNbv(args, dir.path());
    EXPECT_EQ(r.exit_code, 1) << args[0] << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "nosuch.yaml")) << r.err;
  }
  // --pose within the bounds of poses.csv.
  for (const std::string pose : {"1e300,0,0", "-1.5,0,1e300", "20000,0,0"}) {
    const auto r =
        runNbv({"render", "--scene", test::defaultScenePath(), "--pose", pose, "--out", dir / "p"},
               dir.path());
    EXPECT_EQ(r.exit_code, 2) << pose << ": " << r.err;
    EXPECT_TRUE(contains(r.err, "--pose")) << r.err;
    EXPECT_FALSE(fs::exists(dir / "p"));
  }
}

TEST(HostileRound3, VideoIsWrittenWholeOrNotAtAllAndNeverIntoItsFrames) {
  TempDir dir("round3-video");
  const fs::path frames = dir.path() / "frames";
  fs::create_directories(frames);
  for (int i = 0; i < 3; ++i)
    cv::imwrite((frames / ("00000" + std::to_string(i) + ".png")).string(),
                cv::Mat(64, 96, CV_8UC3, cv::Scalar(40 * i, 80, 120)));
  // --out one of the frames: refused, the frame intact.
  const std::string frame0 = readText((frames / "000000.png").string());
  auto r = runNbv(
      {"video", frames.string(), "--out", (frames / "000000.png").string(), "--force", "--quiet"},
      dir.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(readText((frames / "000000.png").string()), frame0);
  // A previous video stays as it was when a frame cannot be read or has another size.
  writeText(dir / "v.mp4", "previous video");
  writeText((frames / "000003.png").string(), std::string("\x89PNG\r\n\x1a\n", 8));
  r = runNbv({"video", frames.string(), "--out", dir / "v.mp4", "--force", "--quiet"}, dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "000003.png")) << r.err;
  EXPECT_EQ(readText(dir / "v.mp4"), "previous video");
  cv::imwrite((frames / "000003.png").string(), cv::Mat(100, 40, CV_8UC3, cv::Scalar(0)));
  r = runNbv({"video", frames.string(), "--out", dir / "v.mp4", "--force", "--quiet"}, dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "000003.png: the frame is 40x100 px")) << r.err;
  EXPECT_EQ(readText(dir / "v.mp4"), "previous video");
  fs::remove(frames / "000003.png");
  r = runNbv({"video", frames.string(), "--out", dir / "v.mp4", "--force", "--quiet"}, dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(readText(dir / "v.mp4"), "previous video");
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_FALSE(contains(e.path().filename().string(), ".part")) << e.path();
}

TEST(HostileRound3, DetectMonoQuotesPathsInItsCsv) {
  TempDir dir("round3-mono");
  const std::string pair = dir / "pair";
  const auto made =
      runNbv({"render", "--scene", test::defaultScenePath(), "--out", pair}, dir.path());
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string odd = dir / "a,b.png";
  fs::copy_file(pair + "/left.png", odd);
  const auto r = runNbv({"detect", "--mono", odd}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "\n\"" + odd + "\",")) << r.out;
}

TEST(HostileRound3, TheSceneReadersFamilyTableMatchesTheDetectorsFamilies) {
  for (const std::string name :
       {"tag36h11", "tag36h10", "tag25h9", "tag16h5", "tagCircle21h7", "tagCircle49h12",
        "tagCustom48h12", "tagStandard41h12", "tagStandard52h13"}) {
    std::string why;
    const auto fam = TagFamily::create(name, &why);
    ASSERT_TRUE(fam) << why;
    EXPECT_EQ(tagFamilyCodes(name), fam->count()) << name;
  }
  EXPECT_EQ(tagFamilyCodes("tag99h99"), 0);
}

TEST(HostileRound3, AStoppedVideoLeavesThePreviousFile) {
  TempDir dir("round3-video-stop");
  std::vector<std::string> frames;
  for (int i = 0; i < 3; ++i) {
    frames.push_back(dir / ("f" + std::to_string(i) + ".png"));
    cv::imwrite(frames.back(), cv::Mat(64, 96, CV_8UC3, cv::Scalar(10, 20, 30)));
  }
  writeText(dir / "v.mp4", "previous video");
  std::atomic<bool> stop{false};
  std::string why;
  const int n = viz::writeVideo(
      frames, dir / "v.mp4", 5.0, &why, [&stop](int done, int) { stop = done >= 2; }, &stop);
  EXPECT_EQ(n, -2) << why;
  EXPECT_TRUE(contains(why, "interrupted")) << why;
  EXPECT_EQ(readText(dir / "v.mp4"), "previous video");
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path()))
    entries += e.path().extension() != ".png";
  EXPECT_EQ(entries, 1u) << "no temporary left";
}

TEST(HostileRound3, CalibrateChecksItsRigBeforeWritingIt) {
  TempDir dir("round3-calibrate-rig");
  const std::string set = dir / "set";
  const auto boards = runNbv({"render-board", "--views", "8", "--out", set}, dir.path());
  ASSERT_EQ(boards.exit_code, 0) << boards.err;
  // Centimetres typed for metres: a 5 m baseline no reader would take.
  auto r = runNbv({"calibrate", "--left", set + "/left_*.png", "--right", set + "/right_*.png",
                   "--square", "2.5", "--out", dir / "cm.yaml", "--quiet"},
                  dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "--square")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "cm.yaml"));
  // The same images for both eyes: named as such, not as a vertical or implausible rig.
  r = runNbv({"calibrate", "--left", set + "/left_*.png", "--right", set + "/left_*.png", "--out",
              dir / "same.yaml", "--quiet"},
             dir.path());
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, "the same images")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "same.yaml"));
}

/// Writes `text` into the FIFO `path` once a reader has opened it (gives up after 20 s without
/// one, so that a reader that never opens it fails the test instead of hanging it).
void feedFifo(const std::string& path, const std::string& text) {
  const auto t0 = std::chrono::steady_clock::now();
  int fd = -1;
  while ((fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK)) < 0 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20))
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (fd < 0) return;
  ::fcntl(fd, F_SETFL, 0);
  for (std::size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n <= 0) break;
    done += static_cast<std::size_t>(n);
  }
  ::close(fd);
}

TEST(HostileRound3, RigFilesAreReadFromPipesAndFifos) {
  TempDir dir("round3-rig-fifo");
  RigFile rf;
  rf.rig.image_width = 640;
  rf.rig.image_height = 480;
  rf.rig.focal_px = 500;
  rf.rig.cx = 320;
  rf.rig.cy = 240;
  rf.rig.baseline_m = 0.07;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", rf, &why)) << why;
  const std::string text = readText(dir / "rig.yaml");
  const std::string fifo = dir / "rig.fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // nbv rig: the format is recognised from the content, then read: two reads of one stream.
  std::thread writer(feedFifo, fifo, text);
  auto r = runNbv({"rig", fifo}, dir.path());
  writer.join();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.out, "file: " + fifo)) << "named as given: " << r.out;
  EXPECT_TRUE(contains(r.out, "baseline: 0.070000 m")) << r.out;
  // Any --rig: the same.
  writer = std::thread(feedFifo, fifo, text);
  r = runNbv({"simulate", "--rig", fifo, "--trials", "1", "--iterations", "5", "--quiet", "--out",
              dir / "sim"},
             dir.path());
  writer.join();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readJson(dir / "sim/trials/study.json")["baseline_m"], 0.07);
  writer = std::thread(feedFifo, fifo, text);
  r = runNbv({"run", "--rig", fifo, "--steps", "1", "--quiet", "--out", dir / "run"}, dir.path());
  writer.join();
  EXPECT_EQ(r.exit_code, 0) << r.err;
  // A corrupt stream is named as given, with its line; no temporary left behind in the message.
  writer = std::thread(feedFifo, fifo, std::string("a: [\n"));
  r = runNbv({"rig", fifo}, dir.path());
  writer.join();
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(contains(r.err, fifo + ": corrupt YAML")) << r.err;
  EXPECT_FALSE(contains(r.err, "nbv-input-")) << r.err;
}

TEST(HostileRound3, RunNamesTheSceneTagsItNeverLocalized) {
  TempDir dir("round3-hidden-tag");
  // Tags 3 and 7 at one place: one hides the other for the whole run.
  writeText(dir / "scene.yaml",
            "name: hidden\nfamily: tag36h11\ncamera_height_m: 0.5\ntag_size_m: 0.2\n"
            "start: { x: -1.5, y: 0.0, theta: 0.0 }\ntags:\n  - { id: 3, x: 0.0, y: 0.0 }\n"
            "  - { id: 7, x: 0.0, y: 0.0 }\n");
  const auto r = runNbv(
      {"run", "--scene", dir / "scene.yaml", "--steps", "5", "--out", dir / "run", "--quiet"},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "tags 3 and 7 overlap or occlude each other")) << r.err;
  const auto targets = readJson(dir / "run/summary.json")["targets"];
  ASSERT_EQ(targets.size(), 1u) << targets.dump();
  const std::string hidden = targets.contains("3") ? "7" : "3";
  EXPECT_TRUE(contains(
      r.err, "1 of the scene's 2 tags localized; tag " + hidden + " was never seen in both images"))
      << r.err;
}

TEST(HostileRound3, RenderedSliceJsonOfTheWrongTypeOrRangeIsRefusedNamingTheFile) {
  TempDir dir("round3-rendered-json");
  const auto made = runNbv({"study", "--scenes", "1", "--steps", "2", "--methods", "straight",
                            "--fusions", "kalman", "--quiet", "--out", dir / "s"},
                           dir.path());
  ASSERT_EQ(made.exit_code, 0) << made.err;
  const std::string study = readText(dir / "s/raw/study.json"),
                    timing = readText(dir / "s/timing.json");
  struct Case {
    std::string file, from, to, named;
  } cases[] = {
      {"raw/study.json", "\"scenes\": 1", "\"scenes\": 1e300", "'scenes' must be an integer"},
      {"raw/study.json", "\"steps\": 2", "\"steps\": 2.5", "'steps' must be an integer"},
      {"timing.json", "\"wall_seconds\":", "\"wall_seconds\": \"x\", \"w\":", "timing.json"},
      {"timing.json", "\"runs\":", "\"runs\": 5, \"r\":", "timing.json"}};
  for (const Case& c : cases) {
    writeText(dir / "s/raw/study.json", study);
    writeText(dir / "s/timing.json", timing);
    std::string text = readText(dir / ("s/" + c.file));
    const auto at = text.find(c.from);
    ASSERT_NE(at, std::string::npos) << c.file << ": no " << c.from << " in " << text;
    text.replace(at, c.from.size(), c.to);
    writeText(dir / ("s/" + c.file), text);
    const auto r = runNbv({"study", "--merge", dir / "s", "--out", dir / "m"}, dir.path());
    EXPECT_EQ(r.exit_code, 1) << c.to << ": " << r.err;
    EXPECT_TRUE(contains(r.err, dir / ("s/" + c.file))) << r.err;
    EXPECT_TRUE(contains(r.err, c.named)) << r.err;
    EXPECT_FALSE(contains(r.err, "json.exception")) << r.err;
  }
}

TEST(HostileRound3, VideoNamesAFrameSizeMpeg4CannotEncodeNotTheOutput) {
  TempDir dir("round3-video-size");
  // Too wide (MPEG-4's 13-bit sides) and too small: the frame and its size are named, before
  // the encoder (whose own failure says nothing of the cause); an odd size is encoded.
  for (const auto& [name, size] : {std::pair<std::string, cv::Size>{"wide", {8192, 20}},
                                   {"tiny", {1, 1}},
                                   {"odd", {401, 301}}}) {
    fs::create_directories(dir / name);
    for (int i = 0; i < 2; ++i)
      cv::imwrite(dir / (name + "/00000" + std::to_string(i) + ".png"),
                  cv::Mat(size, CV_8UC3, cv::Scalar(40, 80, 120)));
    const auto r =
        runNbv({"video", dir / name, "--out", dir / (name + ".mp4"), "--quiet"}, dir.path());
    if (name == "odd") {
      EXPECT_EQ(r.exit_code, 0) << r.err;
      continue;
    }
    EXPECT_EQ(r.exit_code, 1) << r.err;
    const std::string frame = dir / (name + "/000000.png");
    EXPECT_TRUE(contains(r.err, frame + ": a frame of " + std::to_string(size.width) + "x" +
                                    std::to_string(size.height) +
                                    " px; MPEG-4 encodes frames of "
                                    "2..8191 px per side"))
        << r.err;
    EXPECT_FALSE(fs::exists(dir / (name + ".mp4")));
  }
}

}  // namespace
}  // namespace nbv
