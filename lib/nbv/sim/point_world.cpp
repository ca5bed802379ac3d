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

namespace {
/// Calls fuse(i, measurement) for every target in view; returns the number out of view.
template <typename F>
int observeEach(const PointWorld& w, const Pose2& pose, F&& fuse) {
  int out_of_view = 0;
  for (std::size_t i = 0; i < w.targets.size(); ++i) {
    const Vec2 p = pose.toCamera(w.targets[i]);
    if (!inCommonView(w.rig, p)) {
      ++out_of_view;
      continue;
    }
    const StereoColumns c = project(w.rig, p);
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
  return observeEach(*this, pose, [&](std::size_t i, const StereoMeasurement& m) {
    (*estimates)[i] = fuse((*estimates)[i], m.x_G, m.U_G);
  });
}

int PointWorld::observeAndFuse(const Pose2& pose, FusionMap* fusion,
                               std::vector<TargetEstimate>* estimates) const {
  return observeEach(*this, pose, [&](std::size_t i, const StereoMeasurement& m) {
    (*estimates)[i] = fusion->update(static_cast<int>(i), Observation{pose, m});
  });
}

double PointWorld::meanError(const std::vector<TargetEstimate>& estimates) const {
  double sum = 0.0;
  for (std::size_t i = 0; i < targets.size(); ++i) sum += (estimates[i].mean - targets[i]).norm();
  return targets.empty() ? 0.0 : sum / static_cast<double>(targets.size());
}

}  // namespace nbv
