// `nbv run` and `nbv replay` with --pixels subpixel: the sub-pixel fusion beside kalman and cells,
// its detector noise file (--noise), and the option errors.
#include <Eigen/LU>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/cli_fixture.hpp"
#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/io/observation_log.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/session.hpp"
#include "nbv/study/detector_noise_study.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;
using nbv::test::defaultScenePath;
using nbv::testing::readText;
using nbv::testing::runNbv;
using nbv::testing::TempDir;

namespace {

nlohmann::json summaryOf(const std::string& dir) {
  return nlohmann::json::parse(readText(dir + "/summary.json"));
}

Mat2 covarianceOf(const nlohmann::json& t) {
  Mat2 P;
  for (int k = 0; k < 2; ++k)
    for (int l = 0; l < 2; ++l) P(k, l) = t["covariance"][k][l].get<double>();
  return P;
}

/// Re-fuses the logged continuous columns through SubpixelFusion (frame, pose, u_L, u_R in log
/// order) and expects the logged estimates.
void expectLogReproducedBySubpixel(const std::string& log, const StereoRig& rig,
                                   const DetectorNoise& noise) {
  std::string why;
  const auto rows = readObservationLog(log, &why);
  ASSERT_TRUE(rows) << why;
  ASSERT_FALSE(rows->empty());
  SubpixelFusion fusion(rig, noise);
  for (const ObservationRow& o : *rows) {
    const TargetEstimate* e = fusion.update(o.tag_id, o.frame, o.camera, o.u_left, o.u_right, &why);
    ASSERT_NE(e, nullptr) << why;
    ASSERT_TRUE(o.estimate && o.covariance) << "frame " << o.frame;
    EXPECT_LT((e->mean - *o.estimate).norm(), 1e-9) << "frame " << o.frame;
    EXPECT_LT((e->cov - *o.covariance).norm(), 1e-9 * o.covariance->norm()) << "frame " << o.frame;
  }
}

void expectThreeFusionsReported(const nlohmann::json& s) {
  for (const char* f : {"kalman", "cells", "subpixel"}) {
    ASSERT_TRUE(s["fusion_means"].contains(f)) << f;
    EXPECT_EQ(s["fusion_means"][f]["targets_with_truth"], 4) << f;
    EXPECT_GT(s["fusion_means"][f]["mean_nees"].get<double>(), 0.0) << f;
  }
  EXPECT_EQ(s["fusion_means"]["subpixel"]["rejected_observations"], 0);
  ASSERT_EQ(s["targets"].size(), 4u);
  for (const auto& [id, t] : s["targets"].items()) {
    const auto& sp = t["fusions"]["subpixel"];
    EXPECT_GT(sp["error_m"].get<double>(), 0.0) << id;
    const Mat2 P = covarianceOf(sp);
    EXPECT_GT(P.determinant(), 0.0) << id;
    const Vec2 e = Vec2(sp["estimate"][0].get<double>(), sp["estimate"][1].get<double>()) -
                   Vec2(t["truth"][0].get<double>(), t["truth"][1].get<double>());
    EXPECT_NEAR(sp["nees"].get<double>(), nees(e, P), 1e-9 * nees(e, P)) << id;
    // The fusion in use at the top level.
    EXPECT_EQ(t["estimate"], sp["estimate"]) << id;
  }
}

}  // namespace

// A short closed loop driven by the sub-pixel fusion: all three fusions are reported, the log's
// estimates are the sub-pixel fusion's (re-fusing its columns reproduces them), and replaying the
// recording with the same options gives the same estimates and log.
TEST(SubpixelRun, DrivesTheLoopReportsThreeFusionsAndReplaysTheSame) {
  TempDir tmp;
  const auto r = runNbv("run --steps 60 --pixels subpixel --fusion subpixel --quiet --out " +
                            tmp / "run" + " --record " + tmp / "rec",
                        tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::string why;
  const auto scene = loadScene(defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  const auto s = summaryOf(tmp / "run");
  EXPECT_EQ(s["fusion"], "subpixel");
  EXPECT_EQ(s["pixels"], "subpixel");
  EXPECT_EQ(s["detector_noise"]["source"], "built-in");
  EXPECT_EQ(s["detector_noise"]["phi_bias"].get<double>(), DetectorNoise{}.phi_bias);
  expectThreeFusionsReported(s);
  expectLogReproducedBySubpixel(tmp / "run/observations.csv", scene->rig, DetectorNoise{});

  const auto p = runNbv("replay " + tmp / "rec" +
                            " --pixels subpixel --fusion subpixel --quiet --out " + tmp / "replay",
                        tmp);
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const auto q = summaryOf(tmp / "replay");
  EXPECT_EQ(q["pixels"], "subpixel");
  expectThreeFusionsReported(q);
  for (const auto& [id, t] : s["targets"].items())
    for (const char* f : {"kalman", "cells", "subpixel"})
      for (int k = 0; k < 2; ++k)
        EXPECT_NEAR(q["targets"][id]["fusions"][f]["estimate"][k].get<double>(),
                    t["fusions"][f]["estimate"][k].get<double>(), 1e-12)
            << id << " " << f;
  expectLogReproducedBySubpixel(tmp / "replay/observations.csv", scene->rig, DetectorNoise{});
}

// --noise: the file's model is the one used (a copy of the built-in constants gives the built-in
// covariances; a larger white noise gives larger ones) and is named in summary.json.
TEST(SubpixelRun, NoiseFileIsUsed) {
  TempDir tmp;
  std::string why;
  ASSERT_TRUE(saveDetectorNoise(tmp / "same.yaml", DetectorNoise{}, nullptr, &why)) << why;
  DetectorNoise wider;
  wider.left.sigma_white_px *= 20.0;
  wider.right.sigma_white_px *= 20.0;
  ASSERT_TRUE(saveDetectorNoise(tmp / "wider.yaml", wider, nullptr, &why)) << why;
  const std::string common = "run --steps 12 --pixels subpixel --fusion cells --quiet --out ";
  ASSERT_EQ(runNbv(common + tmp / "builtin", tmp).exit_code, 0);
  const auto r1 = runNbv(common + tmp / "same --noise " + tmp / "same.yaml", tmp);
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const auto r2 = runNbv(common + tmp / "wider --noise " + tmp / "wider.yaml", tmp);
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  const auto b = summaryOf(tmp / "builtin"), s = summaryOf(tmp / "same"),
             w = summaryOf(tmp / "wider");
  EXPECT_EQ(s["detector_noise"]["source"], tmp / "same.yaml");
  EXPECT_EQ(w["detector_noise"]["left"]["sigma_white_px"].get<double>(), wider.left.sigma_white_px);
  // Cells drive all three runs: the same trajectory, so only the noise model differs.
  for (const auto& [id, t] : b["targets"].items()) {
    const Mat2 Pb = covarianceOf(t["fusions"]["subpixel"]);
    const Mat2 Ps = covarianceOf(s["targets"][id]["fusions"]["subpixel"]);
    const Mat2 Pw = covarianceOf(w["targets"][id]["fusions"]["subpixel"]);
    EXPECT_LT((Ps - Pb).norm(), 1e-12 * Pb.norm()) << id;
    EXPECT_GT(Pw.trace(), 1.2 * Pb.trace()) << id;
    EXPECT_EQ(covarianceOf(t["fusions"]["kalman"]),
              covarianceOf(w["targets"][id]["fusions"]["kalman"]))
        << id;
  }
}

// --no-fit-edges: the library's own edges, with the built-in noise model measured on them (named
// in summary.json); the edge fit (the default) moves the detected columns, so the estimates differ.
TEST(SubpixelRun, NoFitEdgesUsesTheLibraryEdgesAndTheirNoiseModel) {
  TempDir tmp;
  const std::string common = "run --steps 12 --quiet --out ";
  ASSERT_EQ(runNbv(common + tmp / "fit", tmp).exit_code, 0);
  const auto r = runNbv(common + tmp / "library --no-fit-edges", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto f = summaryOf(tmp / "fit"), l = summaryOf(tmp / "library");
  EXPECT_EQ(f["detector_noise"]["source"], "built-in");
  EXPECT_EQ(l["detector_noise"]["source"], "built-in (library edges)");
  EXPECT_EQ(l["detector_noise"]["sigma_bias_px"].get<double>(),
            DetectorNoise::libraryEdges().sigma_bias_px);
  EXPECT_NE(DetectorNoise::libraryEdges().sigma_bias_px, DetectorNoise{}.sigma_bias_px);
  for (const auto& [id, t] : f["targets"].items())
    EXPECT_NE(t["estimate"], l["targets"][id]["estimate"]) << id;
  const auto n = runNbv(common + tmp / "n --no-fit-edges --noise " + tmp / "missing.yaml", tmp);
  // A --noise file that cannot be read is exit class 1, as every file (issue 32).
  EXPECT_EQ(n.exit_code, 1) << "an explicit --noise still wins, and is still checked";
}

// Option errors: usage errors (exit 2) naming the option; a --noise file that cannot be read or
// used: exit 1 naming it (one exit class for files, issue 32); nothing run.
TEST(SubpixelRun, BadOptionsAreClearErrors) {
  TempDir tmp;
  {
    const auto r =
        runNbv("run --steps 2 --fusion subpixel --pixels integer --out " + tmp / "a", tmp);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--fusion subpixel"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("--pixels subpixel"), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(tmp / "a/summary.json"));
  }
  {
    const auto r = runNbv("run --steps 2 --pixels half --out " + tmp / "b", tmp);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--pixels"), std::string::npos) << r.err;
  }
  {
    const auto r = runNbv(
        "run --steps 2 --pixels subpixel --noise " + tmp / "none.yaml --out " + tmp / "c", tmp);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find(tmp / "none.yaml"), std::string::npos) << r.err;
  }
  {
    std::ofstream(tmp / "corrupt.yaml") << "%YAML:1.0\nsigma_bias_px: abc\nphi_bias: [1, 2\n";
    const auto r = runNbv(
        "run --steps 2 --pixels subpixel --noise " + tmp / "corrupt.yaml --out " + tmp / "d", tmp);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find(tmp / "corrupt.yaml"), std::string::npos) << r.err;
  }
  {
    std::string why;
    DetectorNoise bad;
    bad.phi_bias = 1.5;
    // saveDetectorNoise writes what it is given; loading it names the bad value.
    ASSERT_TRUE(saveDetectorNoise(tmp / "invalid.yaml", bad, nullptr, &why)) << why;
    const auto r = runNbv(
        "run --steps 2 --pixels subpixel --noise " + tmp / "invalid.yaml --out " + tmp / "e", tmp);
    EXPECT_EQ(r.exit_code, 1) << r.err;
    EXPECT_NE(r.err.find(tmp / "invalid.yaml"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("phi"), std::string::npos) << r.err;
  }
  {
    std::string why;
    ASSERT_TRUE(saveDetectorNoise(tmp / "ok.yaml", DetectorNoise{}, nullptr, &why)) << why;
    const auto r =
        runNbv("run --steps 2 --pixels integer --noise " + tmp / "ok.yaml --out " + tmp / "f", tmp);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--pixels subpixel"), std::string::npos) << r.err;
  }
  {
    const auto r = runNbv(
        "replay " + tmp / "noseq --fusion subpixel --pixels integer --out " + tmp / "g", tmp);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--pixels subpixel"), std::string::npos) << r.err;
  }
  {
    // The point simulator has exact columns: subpixel is refused there.
    const auto r = runNbv(
        "simulate --trials 1 --iterations 10 --fusions kalman,subpixel --out " + tmp / "h", tmp);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("exact projections"), std::string::npos) << r.err;
  }
}

// The default is the most accurate configuration measured (lib/doc/controller.md): the centroid
// driven by the subpixel fusion, with the paper's prediction and flow; kalman and cells beside it.
// --pixels integer is the paper's measurement: no sub-pixel fusion, no noise model.
TEST(SubpixelRun, CentroidAndSubpixelByDefault) {
  TempDir tmp;
  const auto r = runNbv("run --steps 3 --quiet --out " + tmp / "run", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto s = summaryOf(tmp / "run");
  EXPECT_EQ(s["pixels"], "subpixel");
  EXPECT_EQ(s["fusion"], "subpixel");
  EXPECT_EQ(s["method"], "centroid");
  EXPECT_EQ(s["flow"], "paper");
  EXPECT_EQ(s["prediction"], "paper");
  EXPECT_TRUE(s.contains("detector_noise"));
  for (const char* f : {"kalman", "cells", "subpixel"}) EXPECT_TRUE(s["fusion_means"].contains(f));
  const auto ri =
      runNbv("run --steps 3 --quiet --pixels integer --fusion cells --out " + tmp / "integer", tmp);
  ASSERT_EQ(ri.exit_code, 0) << ri.err;
  const auto si = summaryOf(tmp / "integer");
  EXPECT_EQ(si["pixels"], "integer");
  EXPECT_FALSE(si.contains("detector_noise"));
  EXPECT_FALSE(si["fusion_means"].contains("subpixel"));
}

// The pipeline accepts a null `why`: invalid options give nullptr, not a crash.
TEST(SessionNullWhy, CreateWithBadOptionsReturnsNull) {
  SessionOptions bad;
  bad.dump_every = -1;
  EXPECT_EQ(Session::create(bad, nullptr), nullptr);
  SessionOptions sub;
  sub.fusion = Fusion::Subpixel;  // without Pixels::Subpixel
  sub.pixels = Pixels::Integer;
  EXPECT_FALSE(sub.isValid(nullptr));
  EXPECT_EQ(Session::create(sub, nullptr), nullptr);
  std::string why;
  EXPECT_EQ(Session::create(sub, &why), nullptr);
  EXPECT_NE(why.find("needs subpixel pixels"), std::string::npos) << why;
}
