// Cost of one iteration of Algorithm 1 (plan + move + observe + fuse) for each method, on the
// paper's set-up. The full study's wall time is reported by `nbv simulate` itself.
#include <benchmark/benchmark.h>

#include "sim/study.hpp"

using namespace nbv;

static void BM_Iteration(benchmark::State& state) {
  const Method method = static_cast<Method>(state.range(0));
  StudyOptions opt;
  SplitMix64 rng(trialSeed(opt.seed, 0));
  const Pose2 start{Vec2(-1.5, 0.0), 0.0};
  PointWorld world{opt.planner.rig, opt.planner.noise,
                   drawTargets(rng, 4, Vec2::Zero(), 1.0, opt.planner.rig, start)};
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

BENCHMARK_MAIN();
