// nbv detect: one rendered stereo pair of known truth through the command: the CSV and JSON
// tables, the annotated pair, --mono, and the exit codes (2 usage, 1 runtime, 3 no tag).
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli_fixture.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/stereo/shared_errors.hpp"
#include "nbv_test/data.hpp"

using nbv::testing::CommandResult;
using nbv::testing::runNbv;
using nbv::testing::TempDir;
namespace fs = std::filesystem;

namespace nbv {
namespace {

/// The default scene's pair rendered from its start with `border_bits` tags, and its rig file.
struct Pair {
  TempDir dir{"detect"};
  Scene scene;
  std::string left, right, rig;
  explicit Pair(int border_bits) {
    std::string why;
    scene = *loadScene(test::defaultScenePath(), &why);
    rig = dir / "rig.yaml";
    RigFile rf;
    rf.rig = scene.rig;
    EXPECT_TRUE(saveRigFile(rig, rf, &why)) << why;
    const CommandResult r =
        runNbv("render --scene '" + test::defaultScenePath() + "' --border-bits " +
                   std::to_string(border_bits) + " --out '" + (dir / "img") + "'",
               dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    left = dir / "img/left.png";
    right = dir / "img/right.png";
  }
  std::string args() const { return "detect '" + left + "' '" + right + "' --rig '" + rig + "'"; }
};

TEST(DetectCommand, CsvHasEveryTagAtItsTruePositionInTheRigFrame) {
  Pair p(2);
  const CommandResult r = runNbv(p.args() + " --family tag36h11 --border-bits 2", p.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = testing::csvRowsOf(r.out);
  ASSERT_EQ(rows.size(), p.scene.tags.size() + 1) << r.out;
  const std::vector<std::string>& h = rows[0];
  auto col = [&](const std::string& name) {
    const auto it = std::find(h.begin(), h.end(), name);
    EXPECT_NE(it, h.end()) << name;
    return static_cast<std::size_t>(it - h.begin());
  };
  EXPECT_EQ(h[0], "id");
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const auto& row = rows[i];
    ASSERT_EQ(row.size(), h.size());
    const SceneTag* t = p.scene.findTag(std::stoi(row[0]));
    ASSERT_NE(t, nullptr) << row[0];
    const Vec2 truth = p.scene.start.toCamera(t->position);  // the rig frame: (x, z)
    for (const char* f : {"kalman", "cells", "subpixel"}) {
      const std::string n = f;
      const Vec2 est(std::stod(row[col(n + "_x")]), std::stod(row[col(n + "_z")]));
      Mat2 P;
      P << std::stod(row[col(n + "_cov_xx")]), std::stod(row[col(n + "_cov_xz")]),
          std::stod(row[col(n + "_cov_xz")]), std::stod(row[col(n + "_cov_zz")]);
      EXPECT_GT(P.determinant(), 0.0) << f;
      const Vec2 e = est - truth;
      // within 4 sigma along every direction (NEES of 2 dof below 16)
      EXPECT_LT(e.dot(P.inverse() * e), 16.0) << f << " tag " << row[0] << " error " << e.norm();
    }
    EXPECT_GT(std::stod(row[col("disparity_px")]), 0.0);
  }
}

TEST(DetectCommand, JsonAnnotateAndMono) {
  Pair p(1);
  const std::string png = p.dir / "annotated.png";
  CommandResult r = runNbv(p.args() + " --json --annotate '" + png + "'", p.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["family"], "tag36h11");
  EXPECT_EQ(j["border_bits"], 1);
  EXPECT_FALSE(j["rectified"].get<bool>());
  ASSERT_EQ(j["tags"].size(), p.scene.tags.size());
  for (const auto& t : j["tags"]) {
    EXPECT_EQ(t["left"]["corners"].size(), 4u);
    for (const char* f : {"kalman", "cells", "subpixel"})
      EXPECT_GT(t["fusions"][f]["sqrt_trace_m"].get<double>(), 0.0) << f;
  }
  EXPECT_TRUE(fs::is_regular_file(png));
  EXPECT_GT(fs::file_size(png), 1000u);
  r = runNbv("detect --mono '" + p.left + "' '" + p.right + "'", p.dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = testing::csvRowsOf(r.out);
  ASSERT_EQ(rows.size(), 2 * p.scene.tags.size() + 1) << r.out;
  EXPECT_EQ(rows[0].size(), 14u);
}

TEST(DetectCommand, TheCalibrationsUncertaintyIsConsideredAsInReplay) {
  // A rig file without calibration_sd gets the stated default (the covariances widen by the
  // calibration's shared part); the rig file's own deviations replace it; --calibration-sd none
  // gives the pixel-noise covariance alone; a bad value is a usage error naming the option.
  Pair p(1);
  auto subpixelTrace = [&](const std::string& extra, const std::string& rig, std::string* source) {
    const CommandResult r = runNbv(
        "detect '" + p.left + "' '" + p.right + "' --rig '" + rig + "' --json" + extra, p.dir);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    *source = j.contains("shared_errors") ? j["shared_errors"]["source"].get<std::string>() : "";
    double sum = 0;
    for (const auto& t : j["tags"]) sum += t["fusions"]["subpixel"]["sqrt_trace_m"].get<double>();
    return sum;
  };
  std::string source;
  const double none = subpixelTrace(" --calibration-sd none", p.rig, &source);
  EXPECT_EQ(source, "");
  const double stated = subpixelTrace("", p.rig, &source);
  EXPECT_EQ(source, "the stated default");
  EXPECT_GT(stated, 1.2 * none);
  // The rig file's own deviations, five times the default's baseline and focal ones.
  std::string why;
  RigFile rf = *loadRigFile(p.rig, &why);
  CalibrationUncertainty c = defaultCalibrationUncertainty();
  c.baseline_rel = c.focal_rel = 0.005;
  rf.calibration_sd = c;
  const std::string rig_sd = p.dir / "rig_sd.yaml";
  ASSERT_TRUE(saveRigFile(rig_sd, rf, &why)) << why;
  const double own = subpixelTrace("", rig_sd, &source);
  EXPECT_NE(source.find("rig_sd.yaml (calibration_sd)"), std::string::npos) << source;
  EXPECT_GT(own, 1.5 * stated);
  // --calibration-sd wins over the rig file.
  EXPECT_NEAR(subpixelTrace(" --calibration-sd default", rig_sd, &source), stated, 1e-12);
  const CommandResult bad = runNbv(p.args() + " --calibration-sd focal=2", p.dir);
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("--calibration-sd focal=2"), std::string::npos) << bad.err;
}

TEST(DetectCommand, NoTagExits3NamingTheFamilyAndBorderTried) {
  Pair p(2);  // Kalibr-style tags: the stock family sees none
  CommandResult r = runNbv(p.args(), p.dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("tag36h11 with a 1-bit border"), std::string::npos) << r.err;
  EXPECT_EQ(testing::csvRowsOf(r.out).size(), 1u) << r.out;  // the header only
  r = runNbv("detect --mono '" + p.left + "'", p.dir);
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("tag36h11 with a 1-bit border"), std::string::npos) << r.err;
}

TEST(DetectCommand, BadInputExits2Or1NamingTheOption) {
  Pair p(1);
  const std::pair<std::string, std::string> usage[] = {
      {"detect '" + p.left + "' --rig '" + p.rig + "'", "two images"},
      {"detect '" + p.left + "' '" + p.right + "'", "--rig"},
      {p.args() + " --border-bits 3", "--border-bits"},
      {p.args() + " --family tag99h1", "--family"},
      {p.args() + " --family tagStandard41h12 --border-bits 2", "tagStandard41h12"},
      {p.args() + " --decimate 0.5", "--decimate"},
      {p.args() + " --max-hamming 3", "--max-hamming"},
      {p.args() + " --sigma-px 0", "--sigma-px"},
      {"detect --mono '" + p.left + "' --rig '" + p.rig + "'", "--mono"}};
  for (const auto& [args, what] : usage) {
    const CommandResult r = runNbv(args, p.dir);
    EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << args << "\n" << r.err;
  }
  CommandResult r = runNbv(
      "detect '" + (p.dir / "missing.png") + "' '" + p.right + "' --rig '" + p.rig + "'", p.dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("missing.png"), std::string::npos) << r.err;
  // images of another size than the rig's
  const std::string small_rig = p.dir / "small.yaml";
  RigFile rf;
  rf.rig.image_width = 640;
  rf.rig.image_height = 480;
  std::string why;
  ASSERT_TRUE(saveRigFile(small_rig, rf, &why)) << why;
  r = runNbv("detect '" + p.left + "' '" + p.right + "' --rig '" + small_rig + "'", p.dir);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("640x480"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace nbv
