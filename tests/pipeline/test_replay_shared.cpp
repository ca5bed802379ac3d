// nbv replay and the shared errors (lib/nbv/pipeline/replay_shared.hpp, lib/doc/fusions.md "Where
// the uncertainty comes from"): the rig file's calibration_sd or the stated default widen the
// covariance and leave the estimates alone; a recording of nbv run's ideal world declares itself
// exact and replays as before; --calibration-sd and --odometry-sd refuse bad values clearly.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "nbv/io/csv.hpp"
#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

namespace {

using nbv::test::runNbv;
using nbv::test::TempDir;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json summary(const std::string& dir) {
  return nlohmann::json::parse(slurp(dir + "/summary.json"));
}

/// observations.csv's columns `names`, row by row.
std::vector<std::vector<std::string>> columns(const std::string& path,
                                              const std::vector<std::string>& names) {
  std::vector<std::vector<std::string>> out;
  auto rd = nbv::csv::Reader::open(path, nullptr);
  EXPECT_TRUE(rd) << path;
  if (!rd) return out;
  nbv::csv::Row row;
  std::vector<std::size_t> at;
  if (rd->next(&row))
    for (const std::string& c : names)
      at.push_back(std::find(row.fields.begin(), row.fields.end(), c) - row.fields.begin());
  while (rd->next(&row)) {
    std::vector<std::string> v;
    for (std::size_t i : at) v.push_back(i < row.fields.size() ? row.fields[i] : "?");
    out.push_back(v);
  }
  return out;
}

const std::vector<std::string> kEstimates{"frame", "tag_id", "u_left", "u_right", "est_x", "est_y"};

/// Every row's cov_xx and cov_yy of `wide` above those of `narrow` (the same rows).
void expectWider(const std::string& wide, const std::string& narrow) {
  const auto w = columns(wide, {"cov_xx", "cov_yy"});
  const auto n = columns(narrow, {"cov_xx", "cov_yy"});
  ASSERT_EQ(w.size(), n.size());
  ASSERT_GT(w.size(), 10u);
  for (std::size_t i = 0; i < w.size(); ++i)
    for (int k = 0; k < 2; ++k)
      EXPECT_GT(std::stod(w[i][k]), std::stod(n[i][k])) << "row " << i << " of " << wide;
}

/// One ideal recording for the suite (nbv run --record, 15 frames) and its replay as it is.
class ReplayShared : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir();
    auto r =
        runNbv("run --steps 15 --quiet --record " + seq() + " --out " + (*tmp_ / "run"), *tmp_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = runNbv("replay " + seq() + " --quiet --out " + exact(), *tmp_);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }
  static std::string seq() { return *tmp_ / "seq"; }
  static std::string exact() { return *tmp_ / "exact"; }
  std::string obs(const std::string& dir) const { return dir + "/observations.csv"; }
  static TempDir* tmp_;
};
TempDir* ReplayShared::tmp_ = nullptr;

// The ideal world's recording is today's (no calibration_sd, no odometry.yaml) and declares itself
// exact: its replay considers nothing (no shared_errors in summary.json), is byte-identical to a
// replay told to consider nothing, and gives the run's estimates and covariances.
TEST_F(ReplayShared, AnIdealRecordingDeclaresItselfExactAndReplaysAsBefore) {
  EXPECT_EQ(slurp(seq() + "/rig.yaml").find("calibration_sd"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(seq() + "/odometry.yaml"));
  EXPECT_FALSE(summary(exact()).contains("shared_errors"));
  TempDir tmp;
  auto r =
      runNbv("replay " + seq() + " --quiet --calibration-sd none --out " + (tmp / "none"), tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(obs(exact())), slurp(obs(tmp / "none")));
  std::vector<std::string> all = kEstimates;
  for (const char* c : {"cov_xx", "cov_xy", "cov_yy"}) all.push_back(c);
  EXPECT_EQ(columns(obs(*tmp_ / "run"), all), columns(obs(exact()), all));
}

// A user's rig file without calibration_sd (here the recording's rig given with --rig) gets the
// stated default: the same as --calibration-sd default, the estimates unchanged, every covariance
// larger, and summary.json says where the deviations came from.
TEST_F(ReplayShared, ARigFileWithoutTheKeyGetsTheStatedDefault) {
  TempDir tmp;
  std::filesystem::copy_file(seq() + "/rig.yaml", tmp / "rig.yaml");
  auto r = runNbv(
      "replay " + seq() + " --quiet --rig " + (tmp / "rig.yaml") + " --out " + (tmp / "rig"), tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("replay " + seq() + " --quiet --calibration-sd default --out " + (tmp / "default"),
             tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(slurp(obs(tmp / "rig")), slurp(obs(tmp / "default")));
  EXPECT_EQ(columns(obs(tmp / "rig"), kEstimates), columns(obs(exact()), kEstimates));
  expectWider(obs(tmp / "rig"), obs(exact()));
  const auto s = summary(tmp / "rig");
  ASSERT_TRUE(s.contains("shared_errors")) << s.dump();
  EXPECT_NE(s["shared_errors"]["source"].get<std::string>().find("default"), std::string::npos);
  EXPECT_DOUBLE_EQ(s["shared_errors"]["calibration_sd"]["baseline_rel"].get<double>(), 0.001);
  EXPECT_DOUBLE_EQ(s["shared_errors"]["calibration_sd"]["principal_point_px"].get<double>(), 0.3);
}

// A rig file's calibration_sd is what replay considers; --calibration-sd FILE and KEY=VALUE give
// the same; larger deviations than the default's give larger covariances, the same estimates.
TEST_F(ReplayShared, TheRigFilesCalibrationSdIsConsidered) {
  TempDir tmp;
  {
    std::ofstream out(tmp / "rig.yaml");
    out << slurp(seq() + "/rig.yaml")
        << "calibration_sd:\n   baseline_rel: 0.01\n   focal_rel: 0.002\n"
           "   principal_point_px: 0.5\n   vertical_misalignment_px: 0.1\n"
           "   horizontal_misalignment_px: 0.3\n   residual_distortion_px: 0.4\n";
  }
  const std::string inline_sd =
      "baseline_rel=0.01,focal_rel=0.002,principal_point_px=0.5,vertical_misalignment_px=0.1,"
      "horizontal_misalignment_px=0.3,residual_distortion_px=0.4";
  for (const auto& [name, args] : std::vector<std::pair<std::string, std::string>>{
           {"rig", "--rig " + (tmp / "rig.yaml")},
           {"file", "--calibration-sd " + (tmp / "rig.yaml")},
           {"inline", "--calibration-sd " + inline_sd},
           {"default", "--calibration-sd default"}}) {
    auto r = runNbv("replay " + seq() + " --quiet " + args + " --out " + (tmp / name), tmp);
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
  }
  EXPECT_NE(
      summary(tmp / "rig")["shared_errors"]["source"].get<std::string>().find("(calibration_sd)"),
      std::string::npos);
  EXPECT_EQ(slurp(obs(tmp / "rig")), slurp(obs(tmp / "file")));
  EXPECT_EQ(slurp(obs(tmp / "rig")), slurp(obs(tmp / "inline")));
  EXPECT_EQ(columns(obs(tmp / "rig"), kEstimates), columns(obs(exact()), kEstimates));
  expectWider(obs(tmp / "rig"), obs(tmp / "default"));
}

// --odometry-sd: the recorded poses' drift widens the covariance once the rig has moved (the
// first frame is at the exact start), the estimates unchanged.
TEST_F(ReplayShared, OdometrySdWidensTheCovarianceOfMovedFrames) {
  TempDir tmp;
  auto r = runNbv("replay " + seq() +
                      " --quiet --odometry-sd scale_drift=0.01,heading_drift_deg_per_m=0.5 --out " +
                      (tmp / "odo"),
                  tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(columns(obs(tmp / "odo"), kEstimates), columns(obs(exact()), kEstimates));
  const auto w = columns(obs(tmp / "odo"), {"frame", "cov_xx", "cov_yy"});
  const auto n = columns(obs(exact()), {"frame", "cov_xx", "cov_yy"});
  ASSERT_EQ(w.size(), n.size());
  int wider = 0, later = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (w[i][0] == "0") continue;
    ++later;
    wider += std::stod(w[i][1]) + std::stod(w[i][2]) > std::stod(n[i][1]) + std::stod(n[i][2]);
  }
  EXPECT_GT(later, 10);
  EXPECT_EQ(wider, later);
  const auto s = summary(tmp / "odo")["shared_errors"];
  EXPECT_DOUBLE_EQ(s["odometry_sd"]["scale_drift"].get<double>(), 0.01);
  EXPECT_DOUBLE_EQ(s["calibration_sd"]["baseline_rel"].get<double>(), 0.0);  // the recording's
}

// Bad values: a usage error (exit 2) naming the option and what is wrong; a file that cannot be
// read or holds no map: exit 1 naming the file. Nothing is written to --out.
TEST_F(ReplayShared, BadDeviationsAreRefusedClearly) {
  TempDir tmp;
  { std::ofstream(tmp / "nosd.yaml") << "image_width: 640\n"; }
  const struct {
    std::string args;
    int code;
    std::string says;
  } cases[] = {
      {"--calibration-sd baseline_rel=-0.001", 2, "baseline_rel"},
      {"--calibration-sd baseline_rel=0.5", 2, "0 .. 0.1"},
      {"--calibration-sd speed=1", 2, "unknown key 'speed'"},
      {"--calibration-sd focal_rel=abc", 2, "not a finite number"},
      {"--calibration-sd focal_rel=nan", 2, "not a finite number"},
      {"--calibration-sd focal_rel=0.001,focal_rel=0.002", 2, "given twice"},
      {"--calibration-sd " + (tmp / "missing.yaml"), 1, "missing.yaml: cannot open"},
      {"--calibration-sd " + (tmp / "nosd.yaml"), 1, "no 'calibration_sd' map"},
      {"--odometry-sd scale_drift=-1", 2, "scale_drift"},
      {"--odometry-sd heading=1", 2, "unknown key 'heading'"},
      {"--odometry-sd " + (tmp / "nosd.yaml"), 1, "no 'odometry_sd' map"},
  };
  for (const auto& c : cases) {
    const auto r =
        runNbv("replay " + seq() + " --quiet " + c.args + " --out " + (tmp / "out"), tmp);
    EXPECT_EQ(r.exit_code, c.code) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.args.substr(0, c.args.find(' '))), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "out")) << c.args;
  }
}

}  // namespace
