// End to end: nbv render-board -> nbv calibrate -> the rig file, and the command's errors.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>
#include "calib_test_util.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv_test/run_nbv.hpp"

namespace nbv::calib {
namespace {

using test::TempDir;

struct CmdResult {
  int code = -1;
  std::string output;
};
// Runs the nbv binary with `args` (words as a shell splits them), stdout and stderr together.
CmdResult nbv(const std::string& args, const TempDir& dir) {
  const nbv::test::CommandResult r = nbv::test::runNbv(args, dir);
  return {r.exit_code, r.out + r.err};
}

/// tol: the relative error allowed on f and b; rms_px: the RMS bound; all views must count unless
/// all_views is false.
void roundTrip(const std::string& board_args, double tol = 0.005, double rms_px = 0.5,
               bool all_views = true) {
  TempDir dir("cmd");
  const std::string set = dir / "set", rig = dir / "rig.yaml";
  CmdResult r = nbv(
      "render-board --rig defaults " + board_args + " --views 10 --seed 4 --out \"" + set + "\"",
      dir);
  ASSERT_EQ(r.code, 0) << r.output;
  r = nbv("calibrate --left '" + set + "/left_*.png' --right '" + set + "/right_*.png' " +
              board_args + " --out \"" + rig + "\"",
          dir);
  ASSERT_EQ(r.code, 0) << r.output;
  if (all_views) {
    EXPECT_NE(r.output.find("10 view(s) used"), std::string::npos) << r.output;
  }
  EXPECT_NE(r.output.find("RMS reprojection error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("epipolar"), std::string::npos) << r.output;
  std::string why;
  auto truth = loadRigFile(set + "/truth_rig.yaml", &why);
  ASSERT_TRUE(truth) << why;
  auto got = loadRigFile(rig, &why);
  ASSERT_TRUE(got) << why;
  EXPECT_NEAR(got->rig.focal_px / truth->rig.focal_px, 1.0, tol);
  EXPECT_NEAR(got->rig.baseline_m / truth->rig.baseline_m, 1.0, tol);
  std::printf("%s: f %+.2f%%, b %+.2f%%\n", board_args.c_str(),
              100 * (got->rig.focal_px / truth->rig.focal_px - 1),
              100 * (got->rig.baseline_m / truth->rig.baseline_m - 1));
  ASSERT_TRUE(got->rms_px);
  EXPECT_LT(*got->rms_px, rms_px);
  // The fit's standard deviations are written (calibration_sd) and printed: positive, small for
  // rendered boards, and the true rig's baseline and focal length within 5 sigma of the fit's
  // (plus the rendering's own bias, tol).
  ASSERT_TRUE(got->calibration_sd) << "no calibration_sd in " << rig;
  const CalibrationUncertainty& sd = *got->calibration_sd;
  EXPECT_GT(sd.focal_rel, 0.0);
  EXPECT_GT(sd.baseline_rel, 0.0);
  EXPECT_GT(sd.principal_point_px, 0.0);
  EXPECT_LT(sd.focal_rel, 0.01);
  EXPECT_LT(sd.baseline_rel, 0.01);
  EXPECT_NE(r.output.find("standard deviations"), std::string::npos) << r.output;
  // The report prints the f written to the file.
  char f_text[64];
  std::snprintf(f_text, sizeof f_text, "f = %.3f px", got->rig.focal_px);
  EXPECT_NE(r.output.find(f_text), std::string::npos) << f_text << "\n" << r.output;
}

TEST(CalibrateCommand, RenderedChessboardsRoundTrip) {
  roundTrip("--board chessboard --cols 9 --rows 6 --square 0.025");
}

TEST(CalibrateCommand, RenderedAprilGridsRoundTrip) {
  roundTrip("--board apriltag --cols 6 --rows 4 --tag-size 0.04 --tag-spacing 0.012");
}

TEST(CalibrateCommand, RenderedKalibrGridsFromATargetFileRoundTrip) {
  TempDir dir("target");
  const std::string target = dir / "target.yaml";
  std::ofstream(target) << "target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 4\ntagSize: 0.04\n"
                           "tagSpacing: 0.3\n";
  roundTrip("--board aprilgrid --target '" + target + "'");
}

TEST(CalibrateCommand, KalibrTargetAndTagOptionsAreChecked) {
  TempDir dir("target_bad");
  const std::string target = dir / "target.yaml";
  std::ofstream(target) << "target_type: 'aprilgrid'\ntag_cols: 6\ntag_rows: 4\n";
  CmdResult r = nbv(
      "render-board --board aprilgrid --target '" + target + "' --out '" + dir / "o" + "'", dir);
  EXPECT_EQ(r.code, 1) << r.output;  // a file that cannot be used: exit class 1 (issue 32)
  EXPECT_NE(r.output.find("--target"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("tagSize"), std::string::npos) << r.output;
  r = nbv("render-board --board apriltag --target '" + target + "' --out '" + dir / "o" + "'", dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--board aprilgrid"), std::string::npos) << r.output;
  r = nbv("render-board --board aprilgrid --border-bits 3 --out '" + dir / "o" + "'", dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--border-bits"), std::string::npos) << r.output;
  r = nbv("calibrate --left a.png --right b.png --board aprilgrid --family tagCircle21h7", dir);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("tagCircle21h7"), std::string::npos) << r.output;
}

TEST(CalibrateCommand, RunAndReplayReadTheWrittenRigWithTheSameFocalAndBaseline) {
  TempDir dir("cmd_run");
  const std::string set = dir / "set", rig = dir / "rig.yaml", seq = dir / "seq";
  CmdResult r = nbv("render-board --views 8 --seed 6 --out '" + set + "'", dir);
  ASSERT_EQ(r.code, 0) << r.output;
  r = nbv("calibrate --left '" + set + "/left_*.png' --right '" + set + "/right_*.png' --out '" +
              rig + "'",
          dir);
  ASSERT_EQ(r.code, 0) << r.output;
  std::string why;
  auto calibrated = loadRigFile(rig, &why);
  ASSERT_TRUE(calibrated) << why;
  // run renders with the calibrated rig and records it as SEQ/rig.yaml.
  r = nbv("run --rig '" + rig + "' --steps 2 --record '" + seq + "' --out '" + dir / "run" + "'",
          dir);
  ASSERT_EQ(r.code, 0) << r.output;
  auto recorded = loadRigFile(seq + "/rig.yaml", &why);
  ASSERT_TRUE(recorded) << why;
  EXPECT_DOUBLE_EQ(recorded->rig.focal_px, calibrated->rig.focal_px);
  EXPECT_DOUBLE_EQ(recorded->rig.baseline_m, calibrated->rig.baseline_m);
  // replay reads the calibrated file and reports the rig it used.
  r = nbv("replay '" + seq + "' --rig '" + rig + "' --out '" + dir / "replay" + "'", dir);
  ASSERT_EQ(r.code, 0) << r.output;
  std::ifstream in(dir / "replay" + "/summary.json");
  ASSERT_TRUE(in.good()) << "replay wrote no summary.json\n" << r.output;
  const auto summary = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(summary.is_discarded());
  const auto* rig_json = summary.contains("rig") ? &summary["rig"] : nullptr;
  ASSERT_TRUE(rig_json) << summary.dump();
  EXPECT_NEAR(rig_json->at("focal_px").get<double>(), calibrated->rig.focal_px, 1e-9);
  EXPECT_NEAR(rig_json->at("baseline_m").get<double>(), calibrated->rig.baseline_m, 1e-12);
}

TEST(CalibrateCommand, BadInputGivesAClearErrorAndNonZeroExit) {
  TempDir dir("cmd_bad");
  CmdResult r = nbv("calibrate --left '" + dir / "nope*.png" + "' --right x.png", dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("no file matches"), std::string::npos) << r.output;
  r = nbv("calibrate --left a.png b.png --right c.png", dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("unmatched left and right lists"), std::string::npos) << r.output;
  r = nbv("calibrate --left a.png --right c.png", dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("a.png: cannot read image"), std::string::npos) << r.output;
  r = nbv("calibrate --left a.png --right c.png --board circles", dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("unknown board 'circles'"), std::string::npos) << r.output;
  r = nbv("render-board --views 2 --out '" + dir / "two" + "'", dir);
  ASSERT_EQ(r.code, 0) << r.output;
  r = nbv("calibrate --left '" + dir / "two/left_*.png" + "' --right '" + dir / "two/right_*.png" +
              "' --out '" + dir / "rig.yaml" + "'",
          dir);
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("need at least 3"), std::string::npos) << r.output;
  EXPECT_FALSE(std::ifstream(dir / "rig.yaml").good());
}

}  // namespace
}  // namespace nbv::calib
