// `nbv detector-noise` and the noise file: the study on rendered frames and on a recorded
// sequence, the file round trip, bad input.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "app/cli_fixture.hpp"
#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/scene/scene_layout.hpp"
#include "nbv/study/detector_noise_study.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

namespace {

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

const char* const kNoiseFile = R"(%YAML:1.0
---
sigma_bias_px: 0.05
phi_bias: 0.99
left: { mean_px: -0.04, sigma_ar_px: 0.05, phi: 0.9, sigma_white_px: 0.01 }
right: { mean_px: -0.03, sigma_ar_px: 0.04, phi: 0.8, sigma_white_px: 0.02 }
)";

}  // namespace

TEST(NoiseFile, RoundTrip) {
  TempDir tmp;
  DetectorNoise m;
  m.left = EyeNoise{-0.04, 0.05, 0.9, 0.01};
  m.right = EyeNoise{-0.03, 0.04, 0.8, 0.02};
  m.sigma_bias_px = 0.05;
  m.phi_bias = 0.99;
  m.step_image_px = 0.047;
  m.clock_half_size_m = 0.05;
  std::string why;
  ASSERT_TRUE(saveDetectorNoise(tmp / "n.yaml", m, nullptr, &why)) << why;
  auto back = loadDetectorNoise(tmp / "n.yaml", &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->sigma_bias_px, m.sigma_bias_px);
  EXPECT_EQ(back->phi_bias, m.phi_bias);
  EXPECT_EQ(back->step_image_px, m.step_image_px);
  EXPECT_EQ(back->clock_half_size_m, m.clock_half_size_m);
  for (Eye e : kEyes) {
    EXPECT_EQ(back->eye(e).mean_px, m.eye(e).mean_px);
    EXPECT_EQ(back->eye(e).sigma_ar_px, m.eye(e).sigma_ar_px);
    EXPECT_EQ(back->eye(e).phi, m.eye(e).phi);
    EXPECT_EQ(back->eye(e).sigma_white_px, m.eye(e).sigma_white_px);
  }
  // A hand-written file in the documented layout reads.
  writeFile(tmp / "hand.yaml", kNoiseFile);
  back = loadDetectorNoise(tmp / "hand.yaml", &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->right.phi, 0.8);
  EXPECT_EQ(back->step_image_px, 0.0);  // optional: without it, a clock of frames
  writeFile(tmp / "clock.yaml", std::string(kNoiseFile) + "step_image_px: -1\n");
  EXPECT_FALSE(loadDetectorNoise(tmp / "clock.yaml", &why));
  EXPECT_NE(why.find("step_image_px"), std::string::npos) << why;
  writeFile(tmp / "clock.yaml", std::string(kNoiseFile) + "clock_half_size_m: big\n");
  EXPECT_FALSE(loadDetectorNoise(tmp / "clock.yaml", &why));
  EXPECT_NE(why.find("clock_half_size_m"), std::string::npos) << why;
}

TEST(NoiseFile, BadFilesNameTheProblem) {
  TempDir tmp;
  std::string why;
  EXPECT_FALSE(loadDetectorNoise(tmp / "missing.yaml", &why));
  EXPECT_NE(why.find("missing.yaml"), std::string::npos) << why;
  writeFile(tmp / "garbage.yaml", "%YAML:1.0\n---\nleft: [1, 2\n");
  EXPECT_FALSE(loadDetectorNoise(tmp / "garbage.yaml", &why));
  EXPECT_NE(why.find("garbage.yaml"), std::string::npos) << why;
  std::string text = kNoiseFile;
  writeFile(tmp / "nophi.yaml", text.replace(text.find("phi: 0.9,"), 9, ""));
  EXPECT_FALSE(loadDetectorNoise(tmp / "nophi.yaml", &why));
  EXPECT_NE(why.find("left.phi"), std::string::npos) << why;
  text = kNoiseFile;
  writeFile(tmp / "badphi.yaml", text.replace(text.find("phi: 0.8"), 8, "phi: 1.5"));
  EXPECT_FALSE(loadDetectorNoise(tmp / "badphi.yaml", &why));
  EXPECT_NE(why.find("phi must be"), std::string::npos) << why;
  text = kNoiseFile;
  writeFile(tmp / "text.yaml",
            text.replace(text.find("sigma_bias_px: 0.05"), 19, "sigma_bias_px: abc"));
  EXPECT_FALSE(loadDetectorNoise(tmp / "text.yaml", &why));
  EXPECT_NE(why.find("sigma_bias_px"), std::string::npos) << why;
}

// A short study of the default scene: the detector's error against the projected truth is far
// below a pixel, correlated from frame to frame, and the file the command writes loads back.
TEST(DetectorNoiseCommand, DefaultSceneWritesAFileThatLoadsBack) {
  TempDir tmp;
  const auto r = runNbv(
      "detector-noise --frames 120 --paths 2 --random-poses 6 --out " + tmp / "noise.yaml", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("random poses"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("slowly moving poses"), std::string::npos) << r.out;
  std::string why;
  auto m = loadDetectorNoise(tmp / "noise.yaml", &why);
  ASSERT_TRUE(m) << why;
  for (Eye e : kEyes) {
    EXPECT_LT(std::abs(m->eye(e).mean_px), 0.2) << toString(e);
    EXPECT_LT(m->sigmaTotal(e), 0.25) << toString(e);
    EXPECT_GT(m->lag1Correlation(e), 0.5)
        << toString(e);  // slowly moving poses: strongly correlated
  }
  // The report is in the file too.
  std::ifstream in(tmp / "noise.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("lag1_correlation"), std::string::npos);
  EXPECT_NE(text.find("random_poses"), std::string::npos);
  EXPECT_NE(text.find("coverage"), std::string::npos);  // (N7)
  EXPECT_NE(r.out.find("coverage: sds scaled by"), std::string::npos) << r.out;
}

// Several scenes pool into one fit: each scene's paths and detections are those of a study of it
// alone (scene i with seed + i), all of them counted, and one model fitted to them together.
TEST(DetectorNoiseStudy, PoolsSeveralScenesIntoOneFit) {
  std::string why;
  auto a = loadScene(nbv::test::defaultScenePath(), &why);
  ASSERT_TRUE(a) << why;
  RandomSceneOptions ro;
  ro.seed = 5;
  auto b = randomScene(ro, paperBaseScene(), &why);
  ASSERT_TRUE(b) << why;
  DetectorNoiseStudyOptions opt;
  opt.frames = 100;
  opt.paths = 1;
  opt.random_poses = 5;
  const auto ra = studyDetectorNoise(*a, opt, nullptr, nullptr, &why);
  ASSERT_TRUE(ra) << why;
  DetectorNoiseStudyOptions ob = opt;
  ob.seed = opt.seed + 1;
  const auto rb = studyDetectorNoise(*b, ob, nullptr, nullptr, &why);
  ASSERT_TRUE(rb) << why;
  int calls = 0, last = 0, total = 0;
  const auto pooled = studyDetectorNoise(
      std::vector<Scene>{*a, *b}, opt,
      [&](const NoiseStudyProgress& p) {
        EXPECT_GT(p.done, last);
        last = p.done, total = p.total;
        ++calls;
      },
      nullptr, &why);
  ASSERT_TRUE(pooled) << why;
  ASSERT_EQ(pooled->paths.size(), 2u);
  auto same = [](const std::vector<Pose2>& x, const std::vector<Pose2>& y) {
    if (x.size() != y.size()) return false;
    for (std::size_t k = 0; k < x.size(); ++k)
      if (x[k].r != y[k].r || x[k].theta != y[k].theta) return false;
    return true;
  };
  EXPECT_TRUE(same(pooled->paths[0], ra->paths[0]));
  EXPECT_TRUE(same(pooled->paths[1], rb->paths[0]));
  EXPECT_EQ(pooled->detections, ra->detections + rb->detections);
  EXPECT_EQ(pooled->frames, ra->frames + rb->frames);
  EXPECT_EQ(pooled->moving.left.samples, ra->moving.left.samples + rb->moving.left.samples);
  EXPECT_EQ(pooled->random.left.samples, ra->random.left.samples + rb->random.left.samples);
  EXPECT_TRUE(pooled->model.isValid(&why)) << why;
  EXPECT_EQ(total, 2 * (opt.random_poses + opt.frames));
  EXPECT_EQ(last, total);
  EXPECT_GE(calls, total);
}

// Planned paths move as `nbv run` moves with its defaults: the first starts at the scene's start
// and follows the run's trajectory pose for pose; a walk does not.
TEST(DetectorNoiseStudy, PlannedPathsFollowTheRunsTrajectory) {
  TempDir tmp;
  const int frames = 100;
  const auto r = runNbv("run --steps 100 --quiet --out " + tmp / "run", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // trajectory.csv: frame,cam_x,cam_y,cam_theta,...
  std::vector<Pose2> run_path;
  std::ifstream in(tmp / "run/trajectory.csv");
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::stringstream cells(line);
    std::string c[4];
    for (auto& x : c) std::getline(cells, x, ',');
    run_path.push_back(Pose2{Vec2(std::stod(c[1]), std::stod(c[2])), std::stod(c[3])});
  }
  ASSERT_EQ(run_path.size(), static_cast<std::size_t>(frames));
  std::string why;
  auto scene = loadScene(nbv::test::defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  DetectorNoiseStudyOptions opt;
  opt.frames = frames;
  opt.paths = 1;
  opt.random_poses = 0;
  for (NoisePaths kind : {NoisePaths::Planned, NoisePaths::Walk}) {
    opt.path_kind = kind;
    auto rep = studyDetectorNoise(*scene, opt, nullptr, nullptr, &why);
    ASSERT_TRUE(rep) << why;
    ASSERT_EQ(rep->paths.size(), 1u);
    ASSERT_EQ(rep->paths[0].size(), run_path.size());
    double worst = 0.0;
    for (std::size_t k = 0; k < run_path.size(); ++k) {
      const Pose2& p = rep->paths[0][k];
      worst =
          std::max({worst, (p.r - run_path[k].r).norm(), std::abs(p.theta - run_path[k].theta)});
    }
    if (kind == NoisePaths::Planned)
      EXPECT_LT(worst, 1e-9);  // the CSV's 17 significant digits
    else
      EXPECT_GT(worst, 1e-4);
    // The clock: the tags' mean image change (N6) per frame along the path, half size 0.1 m.
    double change = 0.0, n = 0.0;
    for (std::size_t k = 1; k < rep->paths[0].size(); ++k)
      for (const auto& t : scene->tags) {
        if (!inCommonView(scene->rig, rep->paths[0][k].toCamera(t.position), 0.0)) continue;
        change +=
            *imageChangePx(scene->rig, rep->paths[0][k - 1], rep->paths[0][k], t.position, 0.1);
        n += 1;
      }
    EXPECT_EQ(rep->model.clock_half_size_m, 0.1);
    EXPECT_NEAR(rep->model.step_image_px, change / n, 1e-12);
    EXPECT_GT(rep->model.step_image_px, 0.0);
  }
}

// The same report on a recorded sequence with poses.csv and targets.csv.
TEST(DetectorNoiseCommand, RecordedSequence) {
  TempDir tmp;
  auto r = runNbv("run --steps 120 --record " + tmp / "seq" + " --out " + tmp / "run", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("detector-noise --sequence " + tmp / "seq" + " --out " + tmp / "seq.yaml", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("slowly moving poses (480 observations)"), std::string::npos) << r.out;
  std::string why;
  auto m = loadDetectorNoise(tmp / "seq.yaml", &why);
  ASSERT_TRUE(m) << why;
  EXPECT_LT(m->sigmaTotal(Eye::Left), 0.25);
  // Without poses and targets there is no truth to measure against.
  std::filesystem::remove(tmp / "seq/targets.csv");
  r = runNbv("detector-noise --sequence " + tmp / "seq" + " --out " + tmp / "x.yaml", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("targets.csv"), std::string::npos) << r.err;
}

TEST(DetectorNoiseCommand, BadInputGetsAClearError) {
  TempDir tmp;
  auto r = runNbv("detector-noise --scene " + tmp / "nope.yaml" + " --out " + tmp / "n.yaml", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("nope.yaml"), std::string::npos) << r.err;
  r = runNbv("detector-noise --frames 0 --out " + tmp / "n.yaml", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--frames: must be an integer in [3, 1000000], got 0"), std::string::npos)
      << r.err;
  r = runNbv("detector-noise --random-poses -1 --out " + tmp / "n.yaml", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--random-poses: must be an integer in [0, 1000000], got -1"),
            std::string::npos)
      << r.err;
  r = runNbv("detector-noise --path-kind circle --out " + tmp / "n.yaml", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--path-kind"), std::string::npos) << r.err;
  r = runNbv("detector-noise --scene a.yaml --sequence b --out " + tmp / "n.yaml", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("not several"), std::string::npos) << r.err;
  r = runNbv("detector-noise --scene a.yaml --random-scenes 3 --out " + tmp / "n.yaml", tmp);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--random-scenes"), std::string::npos) << r.err;
  // Too few frames per path to see the slow shared drift: the fit says so, no file.
  r = runNbv("detector-noise --frames 20 --paths 1 --random-poses 0 --out " + tmp / "n.yaml", tmp);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("too few"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(tmp / "n.yaml"));
  EXPECT_FALSE(std::filesystem::exists(tmp / "nope.yaml"));
}

// ---------------------------------------------------------------- coverage calibration (N7)

namespace {

// Tracks of four tags 1.3-1.9 m away along a slowly moving, turning path, their residuals drawn
// from `truth_model` (per track, `scale` times it): what a study's moving series hold.
std::vector<CoverageTrack> syntheticTracks(const DetectorNoise& truth_model,
                                           const std::vector<double>& scales, int frames,
                                           std::uint64_t seed) {
  const std::vector<Vec2> targets = {{-0.45, 0.35}, {0.20, -0.55}, {0.60, 0.10}, {-0.10, -0.15}};
  std::mt19937_64 rng(seed);
  std::vector<CoverageTrack> tracks;
  for (std::size_t i = 0; i < scales.size(); ++i) {
    CoverageTrack t;
    t.truth = targets[i % targets.size()];
    const double offset = 0.1 * static_cast<double>(i / targets.size());
    const auto noise = sampleNoiseSeries(scaledNoise(truth_model, scales[i]), frames, rng);
    for (int k = 0; k < frames; ++k) {
      Pose2 p;
      p.r = Vec2(-1.5 + 0.0007 * k, offset + 0.0007 * k);
      p.theta = 0.0002 * k;
      t.poses.push_back(p);
      t.residuals.left.push_back(noise[static_cast<std::size_t>(k)][0]);
      t.residuals.right.push_back(noise[static_cast<std::size_t>(k)][1]);
    }
    tracks.push_back(std::move(t));
  }
  return tracks;
}

DetectorNoise frameClockModel() {
  DetectorNoise m;
  m.step_image_px = 0.0;  // sampleNoiseSeries steps once per frame
  m.left = EyeNoise{0.0, 0.03, 0.8, 0.01};
  m.right = EyeNoise{0.0, 0.03, 0.8, 0.01};
  m.sigma_bias_px = 0.03;
  m.phi_bias = 0.995;
  return m;
}

// The share of the tracks' checkpoints whose fused position lies inside its 95% ellipse, each
// track fused with `model` by the subpixel fusion.
double insideShare(const std::vector<CoverageTrack>& tracks, const DetectorNoise& model,
                   const std::vector<int>& checkpoints) {
  int inside = 0, n = 0;
  for (const CoverageTrack& t : tracks) {
    const StereoRig& rig = t.rig;
    SubpixelFusion f(rig, model);
    for (std::size_t k = 0; k < t.poses.size(); ++k) {
      const auto u = projectGlobal(rig, t.poses[k], t.truth);
      const TargetEstimate* e =
          f.update(0, static_cast<int>(k) + 1, t.poses[k], u->x() + t.residuals.left[k],
                   u->y() + t.residuals.right[k]);
      if (std::find(checkpoints.begin(), checkpoints.end(), static_cast<int>(k) + 1) ==
          checkpoints.end())
        continue;
      const Vec2 d = e->mean - t.truth;
      inside += d.dot(e->cov.ldlt().solve(d)) <= kNees95 ? 1 : 0;
      ++n;
    }
  }
  return static_cast<double>(inside) / n;
}

}  // namespace

// A model that is the truth keeps its sds (k near 1); tags whose errors differ by a factor of six
// fused with the model at their pooled variance are widened until 95% of the checkpoints are
// inside their ellipses, and a calibrated model calibrates to itself.
TEST(CoverageCalibration, WidensAModelTooNarrowForSomeTagsUntil95PercentAreInside) {
  const std::vector<int> checkpoints = {50, 100, 250, 400};
  const DetectorNoise m = frameClockModel();
  const auto honest = syntheticTracks(m, std::vector<double>(48, 1.0), 400, 11);
  const CoverageCalibration c0 = calibrateCoverage(honest, m, checkpoints);
  EXPECT_EQ(c0.samples, 48 * 4);
  EXPECT_GE(c0.factor, 1.0);
  EXPECT_LT(c0.factor, 1.15) << "q95 " << c0.nees_q95;

  std::vector<double> scales;
  for (int i = 0; i < 48; ++i) scales.push_back(i % 2 ? 3.0 : 0.5);
  const auto mixed = syntheticTracks(m, scales, 400, 12);
  const DetectorNoise pooled = scaledNoise(m, std::sqrt((9.0 + 0.25) / 2));  // the pooled variance
  EXPECT_LT(insideShare(mixed, pooled, checkpoints), 0.93);  // too narrow for the noisy half
  const CoverageCalibration c = calibrateCoverage(mixed, pooled, checkpoints);
  EXPECT_GT(c.factor, 1.1) << "q95 " << c.nees_q95;
  EXPECT_GT(c.nees_q95, kNees95);
  const DetectorNoise calibrated = scaledNoise(pooled, c.factor);
  EXPECT_GE(insideShare(mixed, calibrated, checkpoints), 0.95);
  EXPECT_LT(calibrateCoverage(mixed, calibrated, checkpoints).factor, 1.02);
  // Every sd scaled, the means and coefficients kept.
  EXPECT_DOUBLE_EQ(calibrated.sigma_bias_px, pooled.sigma_bias_px * c.factor);
  for (Eye e : kEyes) {
    EXPECT_DOUBLE_EQ(calibrated.eye(e).sigma_ar_px, pooled.eye(e).sigma_ar_px * c.factor);
    EXPECT_DOUBLE_EQ(calibrated.eye(e).sigma_white_px, pooled.eye(e).sigma_white_px * c.factor);
    EXPECT_DOUBLE_EQ(calibrated.eye(e).phi, pooled.eye(e).phi);
    EXPECT_DOUBLE_EQ(calibrated.eye(e).mean_px, pooled.eye(e).mean_px);
  }
  // Too few checkpoints to place a 95% quantile: unchanged.
  const auto few = syntheticTracks(m, std::vector<double>(4, 3.0), 400, 13);
  EXPECT_EQ(calibrateCoverage(few, m, checkpoints).factor, 1.0);
}
