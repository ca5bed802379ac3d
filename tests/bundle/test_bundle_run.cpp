// run and replay --bundle end to end through the built binary, on short rendered runs: on the
// realistic world the bundle-corrected tags are far better than the fusion's and their NEES is in
// its chi-square band, the disparity bias and a 0.3 % baseline error are recovered within their
// sigmas, and a recording replayed without poses.csv is warned about and gets its trajectory
// from the tags.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "nbv/io/sequence.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

namespace nbv {
namespace {

namespace fs = std::filesystem;
using nbv::test::runNbv;
using nbv::test::TempDir;

nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in, nullptr, false);
}

TEST(BundleRun, RealisticRunTagsCorrectedWithNeesInBand) {
  TempDir dir;
  // Three draws of the realistic world (seeds 1, 2, 3), 300 frames each.
  double nees_sum = 0;
  for (int seed = 1; seed <= 3; ++seed) {
    const std::string world = dir / ("w" + std::to_string(seed) + ".yaml");
    test::writeText(
        world, "%YAML:1.0\nname: realistic\nseed: " + std::to_string(seed) + "\nbase: realistic\n");
    const std::string out = dir / ("out" + std::to_string(seed));
    const auto r =
        runNbv({"run", "--world", world, "--steps", "300", "--bundle", "--out", out, "--quiet"},
               dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto s = readJson(out + "/summary.json");
    ASSERT_TRUE(s.contains("bundle")) << s.dump();
    const auto& e = s["bundle"]["evaluation"];
    nees_sum += e["mean_nees"].get<double>();
    if (seed == 1) {
      // Seed 1's calibration error puts the fusion 12.7 mm off; the bundle corrects it.
      const double fused = s["fusion_means"]["subpixel"]["mean_error_m"].get<double>();
      EXPECT_GT(fused, 5e-3);
      EXPECT_LT(e["mean_error_m"].get<double>(), fused / 5);
      // The files.
      EXPECT_TRUE(fs::exists(out + "/bundle.json"));
      std::ifstream est(out + "/bundle_estimates.csv");
      std::string header;
      std::getline(est, header);
      EXPECT_EQ(header.rfind("tag_id,est_x,est_y,cov_xx,cov_xy,cov_yy", 0), 0u) << header;
      int rows = 0;
      for (std::string line; std::getline(est, line);) ++rows;
      EXPECT_EQ(rows, 4);
    }
    // The disparity bias (the right eye's yaw) recovered within 3 sigma, to well below its
    // prior's deviation (0.1 px).
    const auto& yaw = s["bundle"]["rig_correction"]["right_yaw_px"];
    const double truth =
        s["world"]["realization"]["true_rig"]["horizontal_misalignment_px"].get<double>();
    EXPECT_NEAR(yaw["value"].get<double>(), truth, 3 * yaw["sd"].get<double>()) << seed;
    EXPECT_LT(yaw["sd"].get<double>(), 0.05) << seed;
  }
  // The 4 tags of a run share its rig's error, so a run's mean NEES is about one chi-square
  // value of 2 dof, not the mean of 4: over 3 independent draws the mean is chi-square with 6
  // dof over 3 when the covariance is right; its 1 % and 99 % quantiles are 0.29 and 5.6.
  const double nees = nees_sum / 3;
  EXPECT_GT(nees, 0.29);
  EXPECT_LT(nees, 5.6);
}

TEST(BundleRun, RecoversAKnownBaselineErrorOnARenderedRun) {
  TempDir dir;
  // A world whose only error is the baseline: drawn with a 0.3 % deviation (seed 3 draws about
  // -0.4 %), three times the estimator's prior of 0.1 %.
  test::writeText(dir / "world.yaml",
                  "%YAML:1.0\nname: baseline\nseed: 3\nbase: ideal\ncalibration:\n"
                  "  baseline_rel_sd: 0.003\n");
  const auto r = runNbv({"run", "--world", dir / "world.yaml", "--steps", "200", "--step-mm", "1",
                         "--bundle", "--out", dir / "out", "--quiet"},
                        dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = readJson(dir / "out/summary.json");
  const auto& real = s["world"]["realization"];
  const double truth = real["true_rig"]["baseline_m"].get<double>() /
                           real["believed_rig"]["baseline_m"].get<double>() -
                       1.0;
  ASSERT_GT(std::abs(truth), 0.002) << "the seed's draw is too small to test";
  const auto& b = s["bundle"]["rig_correction"]["baseline_rel"];
  const double sd = b["sd"].get<double>();
  EXPECT_NEAR(b["value"].get<double>(), truth, 3 * sd);
  EXPECT_LT(sd, 0.001);
  EXPECT_LT(s["bundle"]["evaluation"]["mean_error_m"].get<double>(),
            s["fusion_means"]["subpixel"]["mean_error_m"].get<double>() / 3);
}

TEST(BundleRun, ReplayWithoutPosesWarnsAndEstimatesTheTrajectory) {
  TempDir dir;
  const auto rec = runNbv({"run", "--world", "realistic", "--steps", "80", "--step-mm", "2",
                           "--record", dir / "rec", "--out", dir / "live", "--quiet"},
                          dir.path());
  ASSERT_EQ(rec.exit_code, 0) << rec.err;
  // The same recording without poses.csv.
  fs::create_directories(dir / "nop");
  for (const char* f : {"left", "right", "rig.yaml", "targets.csv", "noise.yaml"})
    fs::copy(dir / ("rec/" + std::string(f)), dir / ("nop/" + std::string(f)),
             fs::copy_options::recursive);
  const auto plain = runNbv({"replay", dir / "nop", "--out", dir / "plain"}, dir.path());
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_NE(plain.err.find("has no poses"), std::string::npos) << plain.err;
  const auto ps = readJson(dir / "plain/summary.json");
  EXPECT_NE(ps["warnings"].dump().find("has no poses"), std::string::npos);
  const auto r = runNbv(
      {"replay", dir / "nop", "--bundle", "--tag-size-m", "0.2", "--out", dir / "ba"}, dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = readJson(dir / "ba/summary.json");
  const auto& e = s["bundle"]["evaluation"];
  EXPECT_TRUE(e["aligned_to_truth"].get<bool>());
  EXPECT_LT(e["mean_error_m"].get<double>(), 3e-3);
  // Without poses the fusion is a rig at the origin: a metre off.
  EXPECT_GT(ps["fusion_means"]["subpixel"]["mean_error_m"].get<double>(), 0.1);
  // The trajectory against the recorded poses, through the alignment the evaluation found.
  std::map<int, Pose2> truth;
  {
    std::ifstream in(dir / "rec/poses.csv");
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      Pose2 p;
      int f = 0;
      char c = 0;
      std::istringstream row(line);
      row >> f >> c >> p.r.x() >> c >> p.r.y() >> c >> p.theta;
      truth[f] = p;
    }
  }
  const double a = e["alignment"]["rotation_rad"].get<double>();
  const Vec2 t(e["alignment"]["translation_m"][0].get<double>(),
               e["alignment"]["translation_m"][1].get<double>());
  Mat2 R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  std::ifstream tr(dir / "ba/bundle_trajectory.csv");
  std::string line;
  std::getline(tr, line);
  int n = 0;
  double worst = 0;
  while (std::getline(tr, line)) {
    std::istringstream row(line);
    Pose2 p;
    int f = 0;
    char c = 0;
    row >> f >> c >> p.r.x() >> c >> p.r.y() >> c >> p.theta;
    ASSERT_TRUE(truth.count(f)) << line;
    worst = std::max(worst, (R * p.r + t - truth[f].r).norm());
    ++n;
  }
  EXPECT_GT(n, 10);  // keyframes along 16 cm of travel
  EXPECT_LT(worst, 5e-3);

  // --start-pose: the first keyframe placed at the rig's true start (the run's world trajectory,
  // frame 0), so the estimates are in targets.csv's frame and compared without an alignment,
  // which the NEES then means what it says.
  std::ifstream world(dir / "live/world_trajectory.csv");
  std::getline(world, line);
  std::getline(world, line);
  std::vector<double> v;
  {
    std::istringstream row(line);
    for (std::string f; std::getline(row, f, ',');) v.push_back(std::stod(f));
  }
  ASSERT_EQ(v.size(), 7u) << line;
  std::ostringstream start;
  start.precision(17);
  start << v[4] << "," << v[5] << "," << v[6];
  const auto g = runNbv({"replay", dir / "nop", "--bundle", "--tag-size-m", "0.2",
                         "--start-pose=" + start.str(), "--out", dir / "gauge"},
                        dir.path());
  ASSERT_EQ(g.exit_code, 0) << g.err;
  const auto gs = readJson(dir / "gauge/summary.json");
  const auto& ge = gs["bundle"]["evaluation"];
  EXPECT_FALSE(ge["aligned_to_truth"].get<bool>());
  EXPECT_LT(ge["mean_error_m"].get<double>(), 3e-3);
  EXPECT_LT(ge["mean_nees"].get<double>(), 13.8);  // chi2(2) 99.9 %: not aligned, not optimistic
  // A malformed pose and --start-pose without --bundle are usage errors naming the option.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--bundle", "--start-pose", "1,2"},
        std::vector<std::string>{"--start-pose=-1.5,0,0"}}) {
    std::vector<std::string> cmd{"replay", dir / "nop", "--out", dir / "bad"};
    cmd.insert(cmd.end(), args.begin(), args.end());
    const auto bad = runNbv(cmd, dir.path());
    EXPECT_EQ(bad.exit_code, 2) << bad.err;
    EXPECT_NE(bad.err.find("--start-pose"), std::string::npos) << bad.err;
    EXPECT_FALSE(fs::exists(dir / "bad"));
  }
}

}  // namespace
}  // namespace nbv

namespace nbv {
namespace {

TEST(BundleRun, NothingToEstimateIsAWarningNotAFailure) {
  TempDir dir;
  // The default scene with the camera turned away from every tag.
  std::ifstream in(test::defaultScenePath());
  std::string scene((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string start = "start: { x: -1.5, y: 0.0, theta: 0.0 }";
  ASSERT_NE(scene.find(start), std::string::npos);
  scene.replace(scene.find(start), start.size(), "start: { x: -1.5, y: 0.0, theta: 3.14159 }");
  test::writeText(dir / "away.yaml", scene);
  const auto r = runNbv(
      {"run", "--scene", dir / "away.yaml", "--steps", "2", "--bundle", "--out", dir / "out"},
      dir.path());
  EXPECT_NE(r.exit_code, 1) << r.err;  // the run's own no-detection code, not a failure
  EXPECT_NE(r.err.find("bundle adjustment: warning: no estimate"), std::string::npos) << r.err;
  const auto s = readJson(dir / "out/summary.json");
  EXPECT_NE(s["bundle"]["error"].get<std::string>().find("no frame sees a tag"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "out/bundle.json"));
}

}  // namespace
}  // namespace nbv
