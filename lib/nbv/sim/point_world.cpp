#include "nbv/sim/point_world.hpp"

#include <cmath>

namespace nbv {

std::uint64_t trialSeed(std::uint64_t seed, int trial) {
  SplitMix64 mix(seed ^ (0xD1B54A32D192ED03ull * (static_cast<std::uint64_t>(trial) + 1)));
  return mix.next();
}

std::vector<Vec2> drawTargets(SplitMix64& rng, int n, const Vec2& centre, double radius,
                              const StereoRig& rig, const Pose2& start) {
  std::vector<Vec2> targets(n);
  for (;;) {
    bool visible = true;
    for (Vec2& t : targets) {
      const double rad = radius * std::sqrt(rng.uniform()), phi = 2.0 * kPi * rng.uniform();
      t = centre + rad * Vec2(std::cos(phi), std::sin(phi));
      visible = visible && inCommonView(rig, start.toCamera(t));
    }
    if (visible) return targets;
  }
}

StereoColumns projectThroughTruth(const WorldRealization& world, const Vec2& p) {
  const StereoRig& t = world.truth;
  const double f = t.focal_px, hb = 0.5 * t.baseline_m, k1 = world.rig.k1;
  // D^-1: a = a_ideal / (1 + k1 (a / f)^2) by fixed-point steps (|k1 (a/f)^2| << 1 in an image).
  auto undistort = [&](double a_ideal) {
    double a = a_ideal;
    for (int i = 0; i < 4 && k1 != 0.0; ++i) a = a_ideal / (1.0 + k1 * (a / f) * (a / f));
    return a;
  };
  const double yaw = world.rig.right_yaw_rad;
  const double a_left = f * (p.x() + hb) / p.y();
  const double a_right =
      yaw == 0.0 ? f * (p.x() - hb) / p.y() : f * std::tan(std::atan2(p.x() - hb, p.y()) + yaw);
  return {t.cx + undistort(a_left), t.cx + undistort(a_right)};
}

namespace {
/// Calls fuse(i, measurement) for every target in view of the imaging rig from `true_pose`;
/// returns the number out of view. The columns come from the imaging rig, the measurement from
/// w.rig at `pose`.
template <typename F>
int observeEach(const PointWorld& w, const Pose2& true_pose, const Pose2& pose, F&& fuse) {
  int out_of_view = 0;
  for (std::size_t i = 0; i < w.targets.size(); ++i) {
    const Vec2 p = true_pose.toCamera(w.targets[i]);
    if (!inCommonView(w.imagingRig(), p)) {
      ++out_of_view;
      continue;
    }
    const StereoColumns c =
        w.realization ? projectThroughTruth(*w.realization, p) : project(w.rig, p);
    const auto m = measureColumns(w.rig, w.noise, pose, c.u_left, c.u_right);
    if (!m) {
      ++out_of_view;
      continue;
    }
    fuse(i, *m);
  }
  return out_of_view;
}
}  // namespace

int PointWorld::observeAndFuse(const Pose2& pose, std::vector<TargetEstimate>* estimates) const {
  return observeEach(*this, pose, pose, [&](std::size_t i, const StereoMeasurement& m) {
    (*estimates)[i] = fuse((*estimates)[i], m.x_G, m.U_G);
  });
}

int PointWorld::observeAndFuse(const Pose2& pose, FusionMap* fusion,
                               std::vector<TargetEstimate>* estimates) const {
  return observeAndFuse(pose, pose, fusion, estimates);
}

int PointWorld::observeAndFuse(const Pose2& true_pose, const Pose2& pose, FusionMap* fusion,
                               std::vector<TargetEstimate>* estimates) const {
  return observeEach(*this, true_pose, pose, [&](std::size_t i, const StereoMeasurement& m) {
    (*estimates)[i] = fusion->update(static_cast<int>(i), Observation{pose, m});
  });
}

double PointWorld::meanError(const std::vector<TargetEstimate>& estimates) const {
  double sum = 0.0;
  for (std::size_t i = 0; i < targets.size(); ++i) sum += (estimates[i].mean - targets[i]).norm();
  return targets.empty() ? 0.0 : sum / static_cast<double>(targets.size());
}

}  // namespace nbv
