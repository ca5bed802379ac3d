// Cost of one observation in the subpixel fusion (iterated EKF on position, shared drift and the
// eyes' AR(1) noise), beside the paper's Kalman update on the same target.
#include <benchmark/benchmark.h>

#include <memory>
#include <random>

#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/filter/target_estimate.hpp"

using namespace nbv;

namespace {

struct Observations {
  std::vector<Pose2> poses;
  std::vector<Vec2> columns;
};

// 1500 frames of the default scene's tag 0 seen from a rig moving 0.1 mm per frame, with noise
// drawn from the built-in model.
Observations makeObservations(const StereoRig& rig) {
  Observations o;
  std::mt19937_64 rng(1);
  const auto noise = sampleNoiseSeries(DetectorNoise{}, 1500, rng);
  for (int k = 0; k < 1500; ++k) {
    Pose2 p{Vec2(-1.5 + 7e-5 * k, 7e-5 * k), 2e-5 * k};
    auto u = projectGlobal(rig, p, Vec2(-0.45, 0.35));
    const auto& n = noise[static_cast<std::size_t>(k)];
    o.poses.push_back(p);
    o.columns.push_back(*u + Vec2(n[0], n[1]));
  }
  return o;
}

}  // namespace

static void BM_SubpixelUpdate(benchmark::State& state) {
  const StereoRig rig;
  const Observations o = makeObservations(rig);
  SubpixelOptions opt;
  opt.bias = state.range(0) == 0 ? BiasHandling::Consider : BiasHandling::Estimate;
  auto fusion = std::make_unique<SubpixelFusion>(rig, DetectorNoise{}, opt);
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == o.poses.size()) {  // a new target every 1500 frames, as in a run
      k = 0;
      fusion = std::make_unique<SubpixelFusion>(rig, DetectorNoise{}, opt);
    }
    benchmark::DoNotOptimize(
        fusion->update(0, static_cast<int>(k), o.poses[k], o.columns[k].x(), o.columns[k].y()));
    ++k;
  }
}
BENCHMARK(BM_SubpixelUpdate)->Arg(0)->Arg(1)->ArgName("estimate_bias");

static void BM_KalmanUpdate(benchmark::State& state) {
  const StereoRig rig;
  const Observations o = makeObservations(rig);
  TargetMap map;
  std::size_t k = 0;
  for (auto _ : state) {
    if (k == o.poses.size()) k = 0;
    auto m = measureColumns(rig, PixelNoise{}, o.poses[k], o.columns[k].x(), o.columns[k].y());
    benchmark::DoNotOptimize(map.update(0, m->x_G, m->U_G));
    ++k;
  }
}
BENCHMARK(BM_KalmanUpdate);

BENCHMARK_MAIN();
