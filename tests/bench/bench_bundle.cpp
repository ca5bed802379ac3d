// Cost of the bundle adjustment (nbv::bundleAdjust: solve and marginal covariances) against the
// number of keyframes, on synthetic corners of 4 tags seen from a rig moving 15 cm with
// odometry: about what `nbv run --bundle` meets after 1500 frames at 176 keyframes. The app
// reports the same times per run in summary.json's bundle.seconds.
#include <benchmark/benchmark.h>

#include <cmath>

#include "nbv/bundle/bundle_adjustment.hpp"
#include "nbv/sim/split_mix64.hpp"

using namespace nbv;

namespace {

std::vector<BundleFrame> frames(const StereoRig& rig, int n) {
  const Vec2 start(-1.5, 0.0);
  const Vec2 tags[4] = {{0.2, 0.3}, {-0.3, -0.25}, {0.6, -0.1}, {0.1, 0.05}};
  RigCorrection truth;
  truth.baseline_rel = 0.001;
  truth.right_yaw_px = 0.1;
  SplitMix64 rng(1);
  std::vector<BundleFrame> out;
  for (int k = 0; k < n; ++k) {
    const double s = static_cast<double>(k) / std::max(1, n - 1);
    BundleFrame f;
    f.frame = k;
    f.odometry = Pose2{Vec2(-1.5 + 0.1 * s, 0.1 * s), -0.05 * s};
    for (int t = 0; t < 4; ++t) {
      const double yaw = std::atan2(start.y() - tags[t].y(), start.x() - tags[t].x());
      BundleTagObservation o;
      o.id = t;
      for (int j = 0; j < 4; ++j)
        for (Eye e : kEyes) {
          Vec2 uv;
          projectTagCorner(rig, truth, *f.odometry, tags[t], 0.0, yaw, 0.08, j, e, &uv);
          (e == Eye::Left ? o.left : o.right)[j] = uv + 0.02 * Vec2(rng.normal(), rng.normal());
        }
      f.tags.push_back(o);
    }
    out.push_back(f);
  }
  return out;
}

}  // namespace

static void BM_BundleAdjust(benchmark::State& state) {
  BundleOptions o;
  o.keyframe_px = 0.0;  // every frame a keyframe
  o.default_tag.half_side_m = 0.08;
  o.threads = 1;
  const auto f = frames(o.rig, static_cast<int>(state.range(0)));
  for (auto _ : state) {
    BundleResult r;
    std::string why;
    if (!bundleAdjust(f, o, &r, nullptr, &why)) state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(r.tags.data());
  }
  state.SetLabel(std::to_string(state.range(0)) + " keyframes");
}
BENCHMARK(BM_BundleAdjust)->Arg(50)->Arg(200)->Arg(800)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
