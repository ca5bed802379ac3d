// The detector noise model (stereo/detector_noise) and the sub-pixel fusion
// (filter/subpixel_fusion).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <vector>

#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/stereo/detector_noise.hpp"

using namespace nbv;

namespace {

// The default scene's targets and a path of the rig: from 1.5 m west of the cluster, 1 mm per
// frame towards the north-east while turning slowly (so the views differ, as in a run).
const std::vector<Vec2> kTargets = {{-0.45, 0.35}, {0.20, -0.55}, {0.60, 0.10}, {-0.10, -0.15}};

Pose2 pathPose(int k) {
  Pose2 p;
  p.r = Vec2(-1.5 + 0.0007 * k, 0.0007 * k);
  p.theta = 0.0002 * k;
  return p;
}

double nees(const TargetEstimate& e, const Vec2& truth) {
  const Vec2 err = e.mean - truth;
  return err.dot(e.cov.ldlt().solve(err));
}

struct MonteCarlo {
  double mean_nees = 0.0;
  Vec2 mean_normalized_error = Vec2::Zero();  // mean of L^-1 e (unit covariance if consistent)
  int samples = 0;
};

// Runs `trials` trials of `frames` frames with noise drawn from `truth_model`, fused with
// `filter_model`, and collects NEES at frame `checkpoint` (0-based).
MonteCarlo runMonteCarlo(const DetectorNoise& truth_model, const DetectorNoise& filter_model,
                         BiasHandling bias, int trials, int frames, int checkpoint,
                         std::uint64_t seed) {
  const StereoRig rig;
  SubpixelOptions opt;
  opt.bias = bias;
  std::mt19937_64 rng(seed);
  MonteCarlo mc;
  for (int t = 0; t < trials; ++t) {
    SubpixelFusion fusion(rig, filter_model, opt);
    std::vector<std::vector<std::array<double, 2>>> noise;
    for (std::size_t i = 0; i < kTargets.size(); ++i)
      noise.push_back(sampleNoiseSeries(truth_model, frames, rng));
    for (int k = 0; k < frames; ++k) {
      const Pose2 pose = pathPose(k);
      for (std::size_t i = 0; i < kTargets.size(); ++i) {
        auto u = projectGlobal(rig, pose, kTargets[i]);
        EXPECT_TRUE(u.has_value());
        const auto& n = noise[i][static_cast<std::size_t>(k)];
        std::string why;
        const TargetEstimate* e =
            fusion.update(static_cast<int>(i), k, pose, u->x() + n[0], u->y() + n[1], &why);
        EXPECT_NE(e, nullptr) << why;
        if (e && k == checkpoint) {
          mc.mean_nees += nees(*e, kTargets[i]);
          const Mat2 L = e->cov.llt().matrixL();
          mc.mean_normalized_error += L.triangularView<Eigen::Lower>().solve(e->mean - kTargets[i]);
          ++mc.samples;
        }
      }
    }
  }
  mc.mean_nees /= mc.samples;
  mc.mean_normalized_error /= mc.samples;
  return mc;
}

// The synthetic noise of sampleNoiseSeries advances one AR(1) step per frame: a frame clock.
DetectorNoise correlatedModel() {
  DetectorNoise m;
  m.step_image_px = 0.0;
  m.left = EyeNoise{-0.05, 0.06, 0.9, 0.03};
  m.right = EyeNoise{-0.04, 0.05, 0.85, 0.035};
  m.sigma_bias_px = 0.04;
  m.phi_bias = 0.99;
  return m;
}

// The same with a constant bias per target (phi_b = 1).
DetectorNoise constantBiasModel() {
  DetectorNoise m = correlatedModel();
  m.phi_bias = 1.0;
  return m;
}

}  // namespace

TEST(ProjectGlobal, MatchesProjectAndTriangulation) {
  const StereoRig rig;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Pose2 pose{Vec2(u(rng), u(rng)), kPi * u(rng)};
    const Vec2 p_cam(0.5 * u(rng), 1.5 + u(rng));
    const Vec2 x_G = pose.toGlobal(p_cam);
    auto cols = projectGlobal(rig, pose, x_G);
    ASSERT_TRUE(cols);
    const StereoColumns ref = project(rig, p_cam);
    EXPECT_NEAR(cols->x(), ref.u_left, 1e-9);
    EXPECT_NEAR(cols->y(), ref.u_right, 1e-9);
    auto back = triangulate(rig, cols->x() - rig.cx, cols->y() - rig.cx);
    ASSERT_TRUE(back);
    EXPECT_LT((pose.toGlobal(*back) - x_G).norm(), 1e-9);
  }
  // Behind the rig: no projection.
  EXPECT_FALSE(projectGlobal(rig, Pose2{}, Pose2{}.toGlobal(Vec2(0.1, -1.0))));
}

TEST(ProjectGlobal, JacobianMatchesFiniteDifferences) {
  const StereoRig rig;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    Pose2 pose{Vec2(u(rng), u(rng)), kPi * u(rng)};
    // Near-degenerate depths (close to the rig) as well as far ones.
    const Vec2 p_cam(0.3 * u(rng), i % 10 == 0 ? 0.06 + 0.01 * (u(rng) + 1.0) : 1.5 + u(rng));
    const Vec2 x = pose.toGlobal(p_cam);
    Mat2 J;
    ASSERT_TRUE(projectGlobal(rig, pose, x, &J));
    const double h = 1e-7;
    Mat2 Jn;
    for (int c = 0; c < 2; ++c) {
      Vec2 dx = Vec2::Zero();
      dx(c) = h;
      Jn.col(c) = (*projectGlobal(rig, pose, x + dx) - *projectGlobal(rig, pose, x - dx)) / (2 * h);
    }
    EXPECT_LT((J - Jn).norm(), 1e-5 * (1.0 + J.norm())) << "pose " << i;
  }
}

TEST(DetectorNoise, Validation) {
  std::string why;
  EXPECT_TRUE(DetectorNoise{}.isValid(&why)) << why;
  EXPECT_TRUE(DetectorNoise::white(0.1).isValid(&why)) << why;
  DetectorNoise m;
  m.left.phi = 1.0;
  EXPECT_FALSE(m.isValid(&why));
  EXPECT_NE(why.find("phi"), std::string::npos);
  m = DetectorNoise{};
  m.right.sigma_white_px = -0.1;
  EXPECT_FALSE(m.isValid(&why));
  EXPECT_NE(why.find("right"), std::string::npos);
  m = DetectorNoise{};
  m.sigma_bias_px = std::nan("");
  EXPECT_FALSE(m.isValid(&why));
  EXPECT_NE(why.find("sigma_bias_px"), std::string::npos);
  m = DetectorNoise{};
  m.left.sigma_white_px = 0.0;
  EXPECT_FALSE(m.isValid(&why));
  m = DetectorNoise{};
  m.phi_bias = 1.0;
  EXPECT_TRUE(m.isValid(&why)) << why;
  m.phi_bias = 1.5;
  EXPECT_FALSE(m.isValid(&why));
  EXPECT_NE(why.find("phi_bias"), std::string::npos);
}

TEST(DetectorNoise, SampledSeriesHaveTheModelsStatistics) {
  // A constant bias per series, so removing each series' mean leaves the fast part alone.
  const DetectorNoise m = constantBiasModel();
  std::mt19937_64 rng(11);
  std::vector<ResidualSeries> series;
  for (int s = 0; s < 400; ++s) {
    ResidualSeries r;
    for (const auto& n : sampleNoiseSeries(m, 300, rng)) {
      r.left.push_back(n[0]);
      r.right.push_back(n[1]);
    }
    series.push_back(r);
  }
  const ResidualStats st = residualStats(series);
  EXPECT_NEAR(st.left.mean_px, m.left.mean_px, 0.01);
  EXPECT_NEAR(st.right.mean_px, m.right.mean_px, 0.01);
  EXPECT_NEAR(st.left.sd_px, m.sigmaTotal(Eye::Left), 0.1 * m.sigmaTotal(Eye::Left));
  EXPECT_NEAR(st.right.sd_px, m.sigmaTotal(Eye::Right), 0.1 * m.sigmaTotal(Eye::Right));
  // Mean removal over 300 samples lowers the lag-1 correlation slightly.
  EXPECT_NEAR(st.left.lag1_correlation, m.left.lag1Correlation(), 0.03);
  EXPECT_NEAR(st.right.lag1_correlation, m.right.lag1Correlation(), 0.03);
  EXPECT_NEAR(st.eye_correlation, 0.0, 0.03);
  // The series means spread as the bias does.
  double b2 = 0;
  for (double b : st.series_bias_px)
    b2 += (b - 0.5 * (st.left.mean_px + st.right.mean_px)) *
          (b - 0.5 * (st.left.mean_px + st.right.mean_px));
  EXPECT_NEAR(std::sqrt(b2 / static_cast<double>(st.series_bias_px.size())), m.sigma_bias_px,
              0.2 * m.sigma_bias_px);
  // The model's own lag-1 correlation counts the bias in.
  EXPECT_GT(m.lag1Correlation(Eye::Left), m.left.lag1Correlation());
  EXPECT_LT(m.lag1Correlation(Eye::Left), 1.0);
}

TEST(DetectorNoise, FitRecoversInjectedConstants) {
  const DetectorNoise m = correlatedModel();
  std::mt19937_64 rng(13);
  std::vector<ResidualSeries> series;
  for (int s = 0; s < 200; ++s) {
    ResidualSeries r;
    for (const auto& n : sampleNoiseSeries(m, 1000, rng)) {
      r.left.push_back(n[0]);
      r.right.push_back(n[1]);
    }
    series.push_back(r);
  }
  DetectorNoise fit;
  std::string why;
  ASSERT_TRUE(fitDetectorNoise(series, &fit, &why)) << why;
  for (Eye e : kEyes) {
    // The mean carries the spread of 200 biases: SE s_b / sqrt(200) = 0.003 px.
    EXPECT_NEAR(fit.eye(e).mean_px, m.eye(e).mean_px, 0.012) << toString(e);
    EXPECT_NEAR(fit.eye(e).phi, m.eye(e).phi, 0.03) << toString(e);
    EXPECT_NEAR(fit.eye(e).sigma_ar_px, m.eye(e).sigma_ar_px, 0.1 * m.eye(e).sigma_ar_px)
        << toString(e);
    EXPECT_NEAR(fit.eye(e).sigma_white_px, m.eye(e).sigma_white_px, 0.15 * m.eye(e).sigma_white_px)
        << toString(e);
  }
  // 200 series of 10 correlation times of the shared part each.
  EXPECT_NEAR(fit.sigma_bias_px, m.sigma_bias_px, 0.2 * m.sigma_bias_px);
  EXPECT_NEAR(fit.phi_bias, m.phi_bias, 0.004);

  // White noise only: no correlation, no bias found.
  series.clear();
  const DetectorNoise w = DetectorNoise::white(0.07);
  for (int s = 0; s < 100; ++s) {
    ResidualSeries r;
    for (const auto& n : sampleNoiseSeries(w, 500, rng)) {
      r.left.push_back(n[0]);
      r.right.push_back(n[1]);
    }
    series.push_back(r);
  }
  ASSERT_TRUE(fitDetectorNoise(series, &fit, &why)) << why;
  for (Eye e : kEyes) {
    EXPECT_NEAR(fit.eye(e).sigmaVarying(), 0.07, 0.005);
    EXPECT_LT(fit.eye(e).lag1Correlation(), 0.03);
  }
  EXPECT_LT(fit.sigma_bias_px, 0.01);
}

TEST(DetectorNoise, FitRejectsTooLittleOrBadData) {
  DetectorNoise fit;
  std::string why;
  EXPECT_FALSE(fitDetectorNoise({}, &fit, &why));
  EXPECT_NE(why.find("too few"), std::string::npos);
  std::vector<ResidualSeries> s(3, ResidualSeries{{0.1, 0.2, 0.0}, {0.1, 0.0, 0.2}});
  EXPECT_FALSE(fitDetectorNoise(s, &fit, &why));  // too short for the slow part
  EXPECT_NE(why.find("too few"), std::string::npos);
  s[1].left[1] = std::nan("");
  EXPECT_FALSE(fitDetectorNoise(s, &fit, &why));
  EXPECT_NE(why.find("finite"), std::string::npos);
  s[1].left.pop_back();
  EXPECT_FALSE(fitDetectorNoise(s, &fit, &why));
  EXPECT_NE(why.find("lengths"), std::string::npos);
}

TEST(SubpixelFusion, NoiselessObservationsGiveTheTruth) {
  const StereoRig rig;
  SubpixelFusion fusion(rig, DetectorNoise::white(0.05));
  for (int k = 0; k < 50; ++k)
    for (std::size_t i = 0; i < kTargets.size(); ++i) {
      auto u = projectGlobal(rig, pathPose(k), kTargets[i]);
      ASSERT_TRUE(u);
      ASSERT_NE(fusion.update(static_cast<int>(i), pathPose(k), u->x(), u->y()), nullptr);
    }
  for (std::size_t i = 0; i < kTargets.size(); ++i) {
    const TargetEstimate* e = fusion.find(static_cast<int>(i));
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->updates, 50);
    EXPECT_LT((e->mean - kTargets[i]).norm(), 1e-9);
  }
  EXPECT_EQ(fusion.find(99), nullptr);
}

TEST(SubpixelFusion, CovarianceSymmetricPositiveDefiniteAndShrinking) {
  const StereoRig rig;
  for (BiasHandling b : {BiasHandling::Estimate, BiasHandling::Consider}) {
    SubpixelOptions opt;
    opt.bias = b;
    SubpixelFusion fusion(rig, correlatedModel(), opt);
    std::mt19937_64 rng(17);
    const auto noise = sampleNoiseSeries(correlatedModel(), 400, rng);
    double last_trace = 1e300;
    for (int k = 0; k < 400; ++k) {
      auto u = projectGlobal(rig, pathPose(k), kTargets[0]);
      const auto& n = noise[static_cast<std::size_t>(k)];
      const TargetEstimate* e = fusion.update(0, k, pathPose(k), u->x() + n[0], u->y() + n[1]);
      ASSERT_NE(e, nullptr);
      const SubpixelFusion::Cov& P = *fusion.stateCovariance(0);
      EXPECT_LT((P - P.transpose()).norm(), 1e-15 * P.norm());
      Eigen::SelfAdjointEigenSolver<SubpixelFusion::Cov> es(P);
      EXPECT_GT(es.eigenvalues().minCoeff(), 0.0) << "frame " << k;
      EXPECT_LE(e->cov.trace(), last_trace * (1.0 + 1e-9)) << "frame " << k;
      last_trace = e->cov.trace();
    }
  }
}

// A static rig cannot tell the shared bias from the bearing: the variance along the direction a
// bias moves the triangulated point (A 1, eq. S3) must stay at least s_b^2 |A 1|^2 however many
// frames are fused, while with white noise it falls as 1/N.
TEST(SubpixelFusion, BiasKeepsTheCovarianceFromShrinkingAsOneOverN) {
  const StereoRig rig;
  const Pose2 pose = pathPose(0);
  const Vec2 x = kTargets[2];
  auto u = projectGlobal(rig, pose, x);
  Mat2 J_p_x;
  const Vec2 p = *triangulate(rig, u->x() - rig.cx, u->y() - rig.cx, &J_p_x);
  EXPECT_LT((pose.toGlobal(p) - x).norm(), 1e-9);
  const Vec2 a = pose.R_CtoG() * J_p_x * Vec2::Ones();
  const Vec2 n = a.normalized();
  for (BiasHandling b : {BiasHandling::Estimate, BiasHandling::Consider}) {
    SubpixelOptions opt;
    opt.bias = b;
    const DetectorNoise m = constantBiasModel();
    SubpixelFusion fusion(rig, m, opt);
    SubpixelFusion white(rig, DetectorNoise::white(0.05), opt);
    const double floor = m.sigma_bias_px * m.sigma_bias_px * a.squaredNorm();
    double white_100 = 0;
    for (int k = 0; k < 2000; ++k) {
      const TargetEstimate* e = fusion.update(0, k, pose, u->x(), u->y());
      const TargetEstimate* w = white.update(0, k, pose, u->x(), u->y());
      ASSERT_NE(e, nullptr);
      ASSERT_NE(w, nullptr);
      const double v = n.dot(e->cov * n);
      EXPECT_GE(v, 0.999 * floor) << "frame " << k;
      if (k == 99) white_100 = n.dot(w->cov * n);
      if (k == 1999) {
        EXPECT_LT(v, 1.5 * floor);                       // saturates at the bias floor
        EXPECT_LT(n.dot(w->cov * n), 0.06 * white_100);  // 1/20 with white noise
      }
    }
  }
}

TEST(SubpixelFusion, RejectsUnusableObservations) {
  const StereoRig rig;
  SubpixelFusion fusion(rig, DetectorNoise{});
  std::string why;
  EXPECT_EQ(fusion.update(1, 0, Pose2{}, 500.0, 510.0, &why), nullptr);
  EXPECT_NE(why.find("disparity"), std::string::npos);
  EXPECT_EQ(fusion.size(), 0u);
  EXPECT_EQ(fusion.update(1, 0, Pose2{}, std::nan(""), 510.0, &why), nullptr);
  EXPECT_NE(why.find("finite"), std::string::npos);
  auto u = projectGlobal(rig, Pose2{}, Vec2(1.5, 0.1));
  ASSERT_TRUE(u);
  ASSERT_NE(fusion.update(1, 5, Pose2{}, u->x(), u->y(), &why), nullptr) << why;
  EXPECT_EQ(fusion.update(1, 5, Pose2{}, u->x(), u->y(), &why), nullptr);
  EXPECT_NE(why.find("not after"), std::string::npos);
  // Turned away: the estimate is behind the rig; the estimate is kept unchanged.
  Pose2 away;
  away.theta = kPi;
  EXPECT_EQ(fusion.update(1, 6, away, u->x(), u->y(), &why), nullptr);
  EXPECT_NE(why.find("behind"), std::string::npos);
  EXPECT_EQ(fusion.find(1)->updates, 1);
}

// White noise of known sigma, the filter told the truth: unbiased, NEES averages 2.
// 150 trials x 4 targets = 600 NEES samples: the mean's sd is 2 / sqrt(600) = 0.08.
TEST(SubpixelFusion, WhiteNoiseMonteCarloIsUnbiasedWithNeesTwo) {
  const DetectorNoise w = DetectorNoise::white(0.07);
  for (int checkpoint : {0, 30, 299}) {
    const MonteCarlo mc = runMonteCarlo(w, w, BiasHandling::Estimate, 150, checkpoint + 1,
                                        checkpoint, 100 + static_cast<std::uint64_t>(checkpoint));
    EXPECT_NEAR(mc.mean_nees, 2.0, 0.3) << "frame " << checkpoint;
    // Each component of the normalized error has sd 1 / sqrt(600) = 0.04 if unbiased.
    EXPECT_LT(mc.mean_normalized_error.cwiseAbs().maxCoeff(), 0.16) << "frame " << checkpoint;
  }
}

// Noise drawn from the full model (offset, shared bias, AR(1), white), the filter told the model:
// the mean NEES over 400 samples lies in its 95% band (2 +- 1.96 * 2 / sqrt(400) = [1.80, 2.20]),
// widened a little for the linearization.
TEST(SubpixelFusion, CorrelatedNoiseMonteCarloNeesInBand) {
  const DetectorNoise m = correlatedModel();
  for (BiasHandling b : {BiasHandling::Estimate, BiasHandling::Consider})
    for (int checkpoint : {10, 100, 499}) {
      const MonteCarlo mc = runMonteCarlo(m, m, b, 100, checkpoint + 1, checkpoint,
                                          200 + static_cast<std::uint64_t>(checkpoint));
      EXPECT_GT(mc.mean_nees, 1.75) << "frame " << checkpoint;
      EXPECT_LT(mc.mean_nees, 2.25) << "frame " << checkpoint;
    }
}

// The same noise fused as if it were white with the same total sd: overconfident, which is what
// the model is for.
TEST(SubpixelFusion, WhiteModelIsOverconfidentOnCorrelatedNoise) {
  const DetectorNoise m = correlatedModel();
  const DetectorNoise w = DetectorNoise::white(m.sigmaTotal(Eye::Left));
  const MonteCarlo mc = runMonteCarlo(m, w, BiasHandling::Estimate, 40, 500, 499, 300);
  EXPECT_GT(mc.mean_nees, 10.0);
}

// The FusionMap adapter (Fusion::Subpixel from makeFusion) gives SubpixelFusion's estimates from
// the Observation's frame, pose and continuous columns, and counts what it cannot use without
// changing the estimate (nor inventing one for an unseen target).
TEST(SubpixelFusionMap, MatchesSubpixelFusionAndCountsRejections) {
  const StereoRig rig;
  DetectorNoise noise;
  const auto map = makeFusion(Fusion::Subpixel, rig, CellOptions{}, noise);
  ASSERT_EQ(map->kind(), Fusion::Subpixel);
  EXPECT_EQ(parseFusion(toString(Fusion::Subpixel)), Fusion::Subpixel);
  SubpixelFusion direct(rig, noise);
  std::mt19937_64 rng(7);
  const auto series = sampleNoiseSeries(noise, 40, rng);
  for (int k = 0; k < 40; ++k) {
    const Pose2 pose = pathPose(k);
    const auto u = projectGlobal(rig, pose, kTargets[0]);
    ASSERT_TRUE(u);
    Observation obs;
    obs.pose = pose;
    obs.m.u_left = u->x() + series[static_cast<std::size_t>(k)][0];
    obs.m.u_right = u->y() + series[static_cast<std::size_t>(k)][1];
    obs.frame = 3 * k;  // gaps of 3 frames
    const TargetEstimate& e = map->update(2, obs);
    const TargetEstimate* d = direct.update(2, 3 * k, pose, obs.m.u_left, obs.m.u_right);
    ASSERT_NE(d, nullptr);
    EXPECT_EQ(e.mean, d->mean) << k;
    EXPECT_EQ(e.cov, d->cov) << k;
    EXPECT_EQ(e.updates, k + 1);
  }
  EXPECT_EQ(map->rejected(), 0);
  // A frame not after the previous one: refused, counted, the estimate unchanged.
  Observation again;
  again.pose = pathPose(39);
  again.m.u_left = 600.0;
  again.m.u_right = 590.0;
  again.frame = 3 * 39;
  const TargetEstimate before = *map->find(2);
  const TargetEstimate& after = map->update(2, again);
  EXPECT_EQ(after.mean, before.mean);
  EXPECT_EQ(after.updates, before.updates);
  EXPECT_EQ(map->rejected(), 1);
  EXPECT_NE(map->lastRejection().find("not after"), std::string::npos) << map->lastRejection();
  // An unseen target with disparity <= 0: no estimate appears.
  Observation bad;
  bad.m.u_left = 500.0;
  bad.m.u_right = 510.0;
  EXPECT_EQ(map->update(9, bad).updates, 0);
  EXPECT_EQ(map->find(9), nullptr);
  EXPECT_EQ(map->size(), 1u);
  EXPECT_EQ(map->rejected(), 2);
}

// (N6): the image change is the centre columns' motion plus the scale's.
TEST(ImageChange, IsTheCentreAndScaleMotionOfTheTag) {
  const StereoRig rig;
  const Pose2 a = pathPose(0);
  const Vec2 x = kTargets[1];
  EXPECT_EQ(*imageChangePx(rig, a, a, x, 0.1), 0.0);
  Pose2 b = a;
  b.r += 0.01 * (x - a.r).normalized();  // 1 cm straight at the target
  b.theta += 0.002;
  const Vec2 ua = *projectGlobal(rig, a, x), ub = *projectGlobal(rig, b, x);
  const double za = a.toCamera(x).y(), zb = b.toCamera(x).y();
  const double expected =
      0.5 * ((ub - ua).cwiseAbs().sum()) + 0.1 * rig.focal_px * std::abs(zb - za) / (zb * zb);
  EXPECT_NEAR(*imageChangePx(rig, a, b, x, 0.1), expected, 1e-12);
  EXPECT_GT(*imageChangePx(rig, a, b, x, 0.1), *imageChangePx(rig, a, b, x, 0.0));
  Pose2 behind = a;
  behind.theta += 3.14159;
  EXPECT_FALSE(imageChangePx(rig, a, behind, x, 0.1));
}

// The image clock of (N2): along a path whose image changes about one unit per frame the
// covariance is close to the frame clock's; a rig that stands still sees the same image, so the
// correlated parts never decorrelate and the covariance stays far above the frame clock's.
TEST(SubpixelFusion, ImageClockCountsTheImagesChangeNotTheFrames) {
  const StereoRig rig;
  DetectorNoise frames_clock = correlatedModel();
  frames_clock.step_image_px = 0.0;
  DetectorNoise image_clock = frames_clock;
  double change = 0.0;
  for (int k = 1; k < 300; ++k)
    change += *imageChangePx(rig, pathPose(k - 1), pathPose(k), kTargets[1], 0.1) / 299.0;
  image_clock.step_image_px = change;
  image_clock.clock_half_size_m = 0.1;
  SubpixelFusion by_frames(rig, frames_clock), by_image(rig, image_clock);
  for (int k = 0; k < 300; ++k) {
    auto u = projectGlobal(rig, pathPose(k), kTargets[1]);
    ASSERT_TRUE(u);
    ASSERT_NE(by_frames.update(0, k, pathPose(k), u->x(), u->y()), nullptr);
    ASSERT_NE(by_image.update(0, k, pathPose(k), u->x(), u->y()), nullptr);
  }
  const double tf = by_frames.find(0)->cov.trace(), ti = by_image.find(0)->cov.trace();
  EXPECT_LT(ti, 1.5 * tf);
  EXPECT_GT(ti, tf / 1.5);

  SubpixelFusion still_frames(rig, frames_clock), still_image(rig, image_clock);
  const Pose2 pose = pathPose(0);
  auto u = projectGlobal(rig, pose, kTargets[1]);
  ASSERT_TRUE(u);
  for (int k = 0; k < 1000; ++k) {
    ASSERT_NE(still_frames.update(0, k, pose, u->x(), u->y()), nullptr);
    ASSERT_NE(still_image.update(0, k, pose, u->x(), u->y()), nullptr);
  }
  // 1000 frames are 10 correlation times of the drift on the frame clock, none on the image
  // clock: the still rig's covariance stays at what one view's correlated noise allows.
  EXPECT_GT(still_image.find(0)->cov.trace(), 5.0 * still_frames.find(0)->cov.trace());
  Mat2 J_p_x;
  triangulate(rig, u->x() - rig.cx, u->y() - rig.cx, &J_p_x);
  const Vec2 a = pose.R_CtoG() * J_p_x * Vec2::Ones();
  const double floor = image_clock.sigma_bias_px * image_clock.sigma_bias_px * a.squaredNorm();
  EXPECT_GE(a.normalized().dot(still_image.find(0)->cov * a.normalized()), 0.999 * floor);
}

namespace nbv {
namespace {

// Issue 21: a noise file with mean_px 1e300 was accepted and every observation then rejected.
TEST(DetectorNoiseRange, ConstantsOutsideTheirPhysicalRangeAreRefused) {
  DetectorNoise m;
  std::string why;
  ASSERT_TRUE(m.isValid(&why)) << why;
  m.left.mean_px = 1e300;
  EXPECT_FALSE(m.isValid(&why));
  EXPECT_NE(why.find("left eye: mean_px, sigma_ar_px and sigma_white_px must be within 10 px"),
            std::string::npos)
      << why;
  m.left.mean_px = -kMaxNoisePx;
  EXPECT_TRUE(m.isValid(&why)) << why;
  m.right.sigma_white_px = 11;
  EXPECT_FALSE(m.isValid(nullptr));
  m.right.sigma_white_px = 0.02;
  m.sigma_bias_px = 1e9;
  EXPECT_FALSE(m.isValid(nullptr));
}

}  // namespace
}  // namespace nbv
