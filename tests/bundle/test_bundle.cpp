// The bundle adjustment on synthetic corners (nbv/bundle/bundle_adjustment.hpp): the residual
// model against a direct projection of known geometry (the rig's project(), the renderer's eye
// rotation), and the recovery of a known baseline error, of a known trajectory without odometry
// and of a principal point and disparity bias, with the truth inside the estimated covariance.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "nbv/bundle/bundle_adjustment.hpp"
#include "nbv/bundle/bundle_report.hpp"
#include "nbv/sim/split_mix64.hpp"

namespace nbv {
namespace {

constexpr double kHalf = 0.08;  // black square of a 0.2 m tag36h11 (8 of 10 bits)

struct SynthTag {
  int id;
  Vec2 centre;
  double yaw;
  double height;
};

/// Four tags in front of the start pose (-1.5, 0) facing it, at different depths.
std::vector<SynthTag> synthTags() {
  const Vec2 start(-1.5, 0.0);
  std::vector<SynthTag> tags{{0, {0.2, 0.3}, 0, 0.0},
                             {1, {-0.3, -0.25}, 0, 0.05},
                             {2, {0.6, -0.1}, 0, -0.04},
                             {3, {0.1, 0.05}, 0, 0.0}};
  for (SynthTag& t : tags) t.yaw = std::atan2(start.y() - t.centre.y(), start.x() - t.centre.x());
  return tags;
}

/// The true poses: a pass 0.6 m towards the tags and sideways, with a turn, n frames (the depths
/// change: a disparity bias and a baseline error then differ).
std::vector<Pose2> synthPath(int n) {
  std::vector<Pose2> out;
  for (int k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) / std::max(1, n - 1);
    Pose2 p;
    p.r = Vec2(-1.5 + 0.6 * s, 0.3 * std::sin(2.0 * s));
    p.theta = -0.12 * std::sin(2.0 * s);
    out.push_back(p);
  }
  return out;
}

/// The frames the true rig (believed rig corrected by `truth`) sees along `path`, with Gaussian
/// corner noise of sigma px; odometry: the true poses (exact) when given.
std::vector<BundleFrame> synthFrames(const StereoRig& rig, const RigCorrection& truth,
                                     const std::vector<Pose2>& path, double sigma, bool odometry,
                                     std::uint64_t seed) {
  SplitMix64 rng(seed);
  std::vector<BundleFrame> frames;
  const auto tags = synthTags();
  for (std::size_t k = 0; k < path.size(); ++k) {
    BundleFrame f;
    f.frame = static_cast<int>(k);
    if (odometry) f.odometry = path[k];
    f.truth = path[k];
    for (const SynthTag& t : tags) {
      BundleTagObservation o;
      o.id = t.id;
      bool ok = true;
      for (int j = 0; j < 4 && ok; ++j)
        for (Eye e : kEyes) {
          Vec2 uv;
          ok = ok &&
               projectTagCorner(rig, truth, path[k], t.centre, t.height, t.yaw, kHalf, j, e, &uv);
          uv += sigma * Vec2(rng.normal(), rng.normal());
          // The library's corner order is not the model's: hand them over rotated.
          (e == Eye::Left ? o.left : o.right)[(j + 1) % 4] = uv;
        }
      if (ok) f.tags.push_back(o);
    }
    frames.push_back(f);
  }
  return frames;
}

BundleOptions synthOptions(const StereoRig& rig) {
  BundleOptions o;
  o.rig = rig;
  o.corner_sigma_px = 0.05;
  o.keyframe_px = 0.0;  // every frame
  o.default_tag.half_side_m = kHalf;
  return o;
}

TEST(BundleModel, ProjectionMatchesTheRigsProjectionAndTheCornerLayout) {
  const StereoRig rig;
  const Pose2 pose{Vec2(-1.5, 0.1), 0.2};
  const Vec2 centre(0.1, 0.3);
  const double yaw = 2.9, h = 0.03;
  for (int j = 0; j < 4; ++j) {
    // Corner j by hand: sigma j along the viewer's right, tau j up.
    const double sigma = (j == 1 || j == 2) ? 1 : -1, tau = j < 2 ? 1 : -1;
    const Vec2 P = centre + sigma * kHalf * Vec2(-std::sin(yaw), std::cos(yaw));
    const Vec2 p = pose.toCamera(P);
    const StereoColumns u = project(rig, p);
    const double v = rig.cy - rig.focal_px * (h + tau * kHalf) / p.y();
    Vec2 l, r;
    ASSERT_TRUE(
        projectTagCorner(rig, RigCorrection{}, pose, centre, h, yaw, kHalf, j, Eye::Left, &l));
    ASSERT_TRUE(
        projectTagCorner(rig, RigCorrection{}, pose, centre, h, yaw, kHalf, j, Eye::Right, &r));
    EXPECT_NEAR(l.x(), u.u_left, 1e-9);
    EXPECT_NEAR(r.x(), u.u_right, 1e-9);
    EXPECT_NEAR(l.y(), v, 1e-9);
    EXPECT_NEAR(r.y(), v, 1e-9);
  }
  // Seen from its front, corner 0 is the top left one in the image.
  Vec2 c0, c2;
  const double facing = std::atan2(pose.r.y() - centre.y(), pose.r.x() - centre.x());
  ASSERT_TRUE(projectTagCorner(rig, {}, pose, centre, 0, facing, kHalf, 0, Eye::Left, &c0));
  ASSERT_TRUE(projectTagCorner(rig, {}, pose, centre, 0, facing, kHalf, 2, Eye::Left, &c2));
  EXPECT_LT(c0.x(), c2.x());
  EXPECT_LT(c0.y(), c2.y());
}

TEST(BundleModel, CorrectionTermsAreTheRigsTheyName) {
  const StereoRig rig;
  const Pose2 pose{Vec2(-1.5, 0.0), 0.0};
  const Vec2 centre(0.0, 0.2);
  RigCorrection c;
  c.baseline_rel = 0.003;
  c.focal_rel = -0.002;
  c.cx_px = 0.4;
  c.cy_px = -0.3;
  const StereoRig corrected = c.apply(rig);
  for (int j = 0; j < 4; ++j) {
    Vec2 l, l0;
    ASSERT_TRUE(projectTagCorner(rig, c, pose, centre, 0.0, kPi, kHalf, j, Eye::Left, &l));
    ASSERT_TRUE(projectTagCorner(corrected, RigCorrection{}, pose, centre, 0.0, kPi, kHalf, j,
                                 Eye::Left, &l0));
    EXPECT_NEAR(l.x(), l0.x(), 1e-9);
    EXPECT_NEAR(l.y(), l0.y(), 1e-9);
  }
  // The right eye's yaw moves its image right by about wR px and its pitch down by about pR px;
  // the left eye does not move.
  RigCorrection turn;
  turn.right_yaw_px = 0.5;
  turn.right_pitch_px = 0.25;
  Vec2 r0, r1, l0, l1;
  ASSERT_TRUE(projectTagCorner(rig, {}, pose, centre, 0.0, kPi, kHalf, 0, Eye::Right, &r0));
  ASSERT_TRUE(projectTagCorner(rig, turn, pose, centre, 0.0, kPi, kHalf, 0, Eye::Right, &r1));
  ASSERT_TRUE(projectTagCorner(rig, {}, pose, centre, 0.0, kPi, kHalf, 0, Eye::Left, &l0));
  ASSERT_TRUE(projectTagCorner(rig, turn, pose, centre, 0.0, kPi, kHalf, 0, Eye::Left, &l1));
  EXPECT_NEAR(r1.x() - r0.x(), 0.5, 0.05);
  EXPECT_NEAR(r1.y() - r0.y(), 0.25, 0.05);
  EXPECT_EQ(l1, l0);
  // The edge bias moves corner 0 (top left) up and left.
  RigCorrection edge;
  edge.edge_bias_px = 0.1;
  Vec2 e1;
  ASSERT_TRUE(projectTagCorner(rig, edge, pose, centre, 0.0, kPi, kHalf, 0, Eye::Left, &e1));
  EXPECT_NEAR(e1.x() - l0.x(), -0.1, 1e-12);
  EXPECT_NEAR(e1.y() - l0.y(), -0.1, 1e-12);
}

TEST(BundleModel, OrderCornersSortsByImagePosition) {
  const TagCornerPixels in{Vec2(10, 20), Vec2(11, 9), Vec2(0, 21), Vec2(1, 10)};
  const TagCornerPixels out = orderCorners(in);
  EXPECT_EQ(out[0], Vec2(1, 10));   // top left
  EXPECT_EQ(out[1], Vec2(11, 9));   // top right
  EXPECT_EQ(out[2], Vec2(10, 20));  // bottom right
  EXPECT_EQ(out[3], Vec2(0, 21));   // bottom left
}

/// 2-D NEES of an estimate against the truth.
double nees(const Vec2& e, const Mat2& P) {
  return e.dot(P.inverse() * e);
}

TEST(BundleAdjustment, RecoversAKnownBaselineError) {
  const StereoRig rig;
  RigCorrection truth;
  truth.baseline_rel = 0.003;  // 0.3 %, three times the prior's deviation
  const auto path = synthPath(60);
  const auto frames = synthFrames(rig, truth, path, 0.05, true, 7);
  BundleOptions o = synthOptions(rig);
  // The synthetic detector has no edge bias: held at zero, the tags' size fixes the scale (with
  // it free, a 0.1 px edge bias and the focal length explain part of a baseline error).
  o.edge_bias_sd_px = 0;
  BundleResult r;
  std::string why;
  ASSERT_TRUE(bundleAdjust(frames, o, &r, nullptr, &why)) << why;
  const double sd = std::sqrt(r.rig.covariance(0, 0));
  EXPECT_LT(sd, 0.0005);  // the tags, not the prior (0.1 %), determine it
  EXPECT_NEAR(r.rig.baseline_rel, 0.003, 3 * sd);
  // The tags: the believed rig's triangulation is 0.3 % off (4.5 mm at 1.5 m); the estimate is
  // within its covariance and well below that.
  const auto tags = synthTags();
  ASSERT_EQ(r.tags.size(), tags.size());
  for (std::size_t i = 0; i < tags.size(); ++i) {
    const Vec2 e = r.tags[i].position - tags[i].centre;
    EXPECT_LT(e.norm(), 1e-3) << "tag " << tags[i].id;
    EXPECT_LT(nees(e, r.tags[i].covariance), 13.8) << "tag " << tags[i].id;  // chi2(2) 99.9 %
  }
  // The believed rig's triangulation of the same corners (what the fusions do) is millimetres
  // off: the test is not passed by the geometry alone.
  double worst = 0;
  for (const BundleTagObservation& seen : frames.front().tags) {
    double ul = 0, ur = 0;
    for (int j = 0; j < 4; ++j) ul += seen.left[j].x() / 4, ur += seen.right[j].x() / 4;
    const auto p = triangulate(rig, ul - rig.cx, ur - rig.cx);
    ASSERT_TRUE(p.has_value());
    worst = std::max(worst, (path.front().toGlobal(*p) - tags[seen.id].centre).norm());
  }
  EXPECT_GT(worst, 3e-3);
}

TEST(BundleAdjustment, AViewSeenBeforeMakesNoKeyframe) {
  // Keyframes count as independent evidence, so a view near one kept before adds none: a path
  // that goes back and forth over the same 200 poses (the next-best-view's dithering) keeps the
  // keyframes of its first pass, where a rule on the motion since the last keyframe would add
  // every return.
  const StereoRig rig;
  const auto pass = synthPath(200);
  std::vector<Pose2> path;
  for (int round = 0; round < 3; ++round)
    for (int k = 0; k < 200; ++k) path.push_back(pass[round % 2 == 0 ? k : 199 - k]);
  BundleOptions o = synthOptions(rig);
  o.keyframe_px = 2.0;
  BundleResult once, thrice;
  std::string why;
  ASSERT_TRUE(
      bundleAdjust(synthFrames(rig, RigCorrection{}, pass, 0.0, true, 3), o, &once, nullptr, &why))
      << why;
  ASSERT_TRUE(bundleAdjust(synthFrames(rig, RigCorrection{}, path, 0.0, true, 3), o, &thrice,
                           nullptr, &why))
      << why;
  EXPECT_GT(once.keyframes, 5);  // the pass moves the tags far more than 2 px
  EXPECT_LT(once.keyframes, static_cast<int>(pass.size()));
  EXPECT_EQ(thrice.keyframes, once.keyframes);
  o.keyframe_px = 0.0;
  BundleResult all;
  ASSERT_TRUE(
      bundleAdjust(synthFrames(rig, RigCorrection{}, path, 0.0, true, 3), o, &all, nullptr, &why))
      << why;
  EXPECT_EQ(all.keyframes, static_cast<int>(path.size()));  // keyframe_px 0: every frame
}

TEST(BundleAdjustment, RecoversTheTrajectoryWithoutOdometry) {
  const StereoRig rig;
  RigCorrection truth;
  truth.cx_px = 0.2;
  truth.right_yaw_px = 0.12;  // a disparity bias of 0.12 px
  truth.right_pitch_px = -0.05;
  const auto path = synthPath(40);
  const auto frames = synthFrames(rig, truth, path, 0.05, false, 11);
  BundleOptions o = synthOptions(rig);
  o.start = path.front();  // the gauge: the first pose, as a sequence's first frame
  BundleResult r;
  std::string why;
  ASSERT_TRUE(bundleAdjust(frames, o, &r, nullptr, &why)) << why;
  EXPECT_FALSE(r.odometry_used);
  ASSERT_EQ(r.trajectory.size(), path.size());
  EXPECT_TRUE(r.trajectory.front().held);
  double worst = 0;
  for (std::size_t k = 0; k < path.size(); ++k) {
    worst = std::max(worst, (r.trajectory[k].pose.r - path[k].r).norm());
    EXPECT_NEAR(wrapAngle(r.trajectory[k].pose.theta - path[k].theta), 0.0, 2e-3);
  }
  EXPECT_LT(worst, 5e-3);  // 0.3 m of travel and a turn, no odometry
  const double sd_yaw = std::sqrt(r.rig.covariance(4, 4));
  EXPECT_NEAR(r.rig.right_yaw_px, 0.12, 3 * sd_yaw);
  EXPECT_LT(sd_yaw, 0.05);
  EXPECT_NEAR(r.rig.right_pitch_px, -0.05, 3 * std::sqrt(r.rig.covariance(5, 5)));
  const BundleEvaluation ev = evaluateBundle(r, {{0, synthTags()[0].centre}}, false);
  EXPECT_EQ(ev.tags_with_truth, 1);
  EXPECT_EQ(ev.poses_with_truth, static_cast<int>(path.size()));
  EXPECT_LT(ev.mean_position_error_m, 5e-3);
}

TEST(BundleAdjustment, NeesOfTheTagsOverManyDrawsIsChiSquare) {
  // 30 independent draws of the calibration error and the noise: the mean NEES of the tags
  // (2 dof) is about 2 when the covariance is right (a band of [1.3, 2.9] for 120 values).
  const StereoRig rig;
  SplitMix64 rng(5);
  double sum = 0;
  int n = 0;
  for (int draw = 0; draw < 30; ++draw) {
    RigCorrection truth;
    truth.baseline_rel = 0.001 * rng.normal();
    truth.focal_rel = 0.001 * rng.normal();
    truth.cx_px = 0.3 * rng.normal();
    truth.cy_px = 0.3 * rng.normal();
    truth.right_yaw_px = 0.1 * rng.normal();
    truth.right_pitch_px = 0.1 * rng.normal();
    const auto path = synthPath(15);
    const auto frames = synthFrames(rig, truth, path, 0.05, true, 100 + draw);
    BundleOptions o = synthOptions(rig);
    o.calibration.residual_distortion_px = 0;  // not drawn
    o.edge_bias_sd_px = 0;
    o.scale_by_variance_factor = false;
    BundleResult r;
    std::string why;
    ASSERT_TRUE(bundleAdjust(frames, o, &r, nullptr, &why)) << why;
    const auto tags = synthTags();
    for (std::size_t i = 0; i < tags.size(); ++i, ++n)
      sum += nees(r.tags[i].position - tags[i].centre, r.tags[i].covariance);
  }
  const double mean = sum / n;
  EXPECT_GT(mean, 1.3);
  EXPECT_LT(mean, 2.9);
}

TEST(BundleAdjustment, RefusesNothingToEstimateAndBadOptions) {
  BundleOptions o;
  BundleResult r;
  std::string why;
  EXPECT_FALSE(bundleAdjust({}, o, &r, nullptr, &why));
  EXPECT_NE(why.find("no frame sees a tag"), std::string::npos) << why;
  o.corner_sigma_px = 0;
  EXPECT_FALSE(bundleAdjust({}, o, &r, nullptr, &why));
  EXPECT_NE(why.find("corner noise"), std::string::npos) << why;
  EXPECT_FALSE(bundleAdjust({}, o, &r, nullptr, nullptr));  // a null why
}

}  // namespace
}  // namespace nbv
