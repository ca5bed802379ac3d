// Cost of one iteration of Algorithm 1 (plan + move + observe + fuse) for each method, on the
// paper's set-up. The full study's wall time is reported by `nbv simulate` itself.
#include <benchmark/benchmark.h>

#include "nbv/study/point_study.hpp"

using namespace nbv;

static void BM_Iteration(benchmark::State& state) {
  const Method method = static_cast<Method>(state.range(0));
  StudyOptions opt;
  SplitMix64 rng(trialSeed(opt.seed, 0));
  const Pose2 start{Vec2(-1.5, 0.0), 0.0};
  PointWorld world{opt.planner.rig,
                   opt.planner.noise,
                   drawTargets(rng, 4, Vec2::Zero(), 1.0, opt.planner.rig, start),
                   {}};
  auto planner = makePlanner(method, opt.planner);
  std::vector<TargetEstimate> est(4);
  Pose2 pose = start;
  world.observeAndFuse(pose, &est);
  int k = 0;
  for (auto _ : state) {
    if (++k == 10000) {  // restart a trial so the state stays in the study's range
      k = 0;
      pose = start;
      est.assign(4, TargetEstimate{});
      world.observeAndFuse(pose, &est);
      planner = makePlanner(method, opt.planner);
    }
    pose = planner->plan(pose, est).pose;
    benchmark::DoNotOptimize(world.observeAndFuse(pose, &est));
  }
  state.SetLabel(toString(method));
}
BENCHMARK(BM_Iteration)->DenseRange(0, 4)->Unit(benchmark::kMicrosecond);

// Cost of fusing one observation of one target, per fusion, along a study-like trajectory (the
// camera moving 0.1 mm per observation and turning slowly): O(1) per observation for the cells
// (vertex cap), whatever the number of observations fused before.
static void BM_FuseObservation(benchmark::State& state) {
  const Fusion kind = static_cast<Fusion>(state.range(0));
  const StereoRig rig;
  const PixelNoise noise;
  const Vec2 target(0.1, 0.2);
  auto fusion = makeFusion(kind, rig, CellOptions{});
  std::vector<Observation> obs;
  for (int k = 0; k < 20000; ++k) {
    Pose2 pose{Vec2(-1.5 + 1e-4 * k * 0.3, 1e-4 * k * 0.9), 0.15 - 2e-5 * k};
    const StereoColumns c = project(rig, pose.toCamera(target));
    if (const auto m = measureColumns(rig, noise, pose, c.u_left, c.u_right))
      obs.push_back({pose, *m});
  }
  std::size_t i = 0;
  for (auto _ : state) {
    if (i == obs.size()) {
      i = 0;
      fusion = makeFusion(kind, rig, CellOptions{});
    }
    benchmark::DoNotOptimize(fusion->update(0, obs[i++]));
  }
  state.SetLabel(toString(kind));
}
BENCHMARK(BM_FuseObservation)->DenseRange(0, 1)->Unit(benchmark::kNanosecond);

BENCHMARK_MAIN();
