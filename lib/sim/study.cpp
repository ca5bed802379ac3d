#include "sim/study.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

namespace nbv {
namespace {

bool isGradient(Method m) {
  return m == Method::Supremum || m == Method::Centroid;
}

double minTrueConstraint(const StereoRig& rig, const Pose2& pose, const std::vector<Vec2>& xs) {
  const Mat2 R = pose.R_CtoG();
  double gmin = std::numeric_limits<double>::infinity();
  for (const Vec2& x : xs) {
    const double g = fovConstraint(rig, pose.r, R, x);
    gmin = std::min(gmin, inCommonView(rig, pose.toCamera(x)) ? g : -std::abs(g));
  }
  return gmin;
}

MethodTrial runMethod(const StudyOptions& opt, const PointWorld& world, const Pose2& start,
                      Method method, double baseline_step, bool details) {
  const auto t0 = std::chrono::steady_clock::now();
  PlannerOptions popt = opt.planner;
  popt.baseline_step_m = baseline_step;
  const auto planner = makePlanner(method, popt);
  MethodTrial out;
  out.method = method;
  const std::size_t n = world.targets.size();
  std::vector<TargetEstimate> est(n);
  Pose2 pose = start;
  out.out_of_view += world.observeAndFuse(pose, &est);
  out.min_g = minTrueConstraint(world.rig, pose, world.targets);
  double s = 0.0;
  out.error_on_grid.reserve(256);
  out.error_on_grid.push_back(world.meanError(est));
  if (details) {
    out.trajectory.reserve(opt.iterations + 1);
    out.trajectory.push_back(pose);
    out.snapshots.emplace_back(0, est);
  }
  for (int k = 1; k <= opt.iterations; ++k) {
    const PlanResult plan = planner->plan(pose, est);
    const double travel = (plan.pose.r - pose.r).norm();
    out.max_step_m = std::max(out.max_step_m, travel);
    pose = plan.pose;
    s += travel;
    out.out_of_view += world.observeAndFuse(pose, &est);
    out.min_g = std::min(out.min_g, minTrueConstraint(world.rig, pose, world.targets));
    const double err = world.meanError(est);
    while (static_cast<double>(out.error_on_grid.size()) * opt.grid_m <= s)
      out.error_on_grid.push_back(err);
    if (details) {
      out.trajectory.push_back(pose);
      if (k % opt.snapshot_every == 0 || k == opt.iterations) out.snapshots.emplace_back(k, est);
    }
  }
  out.distance_m = s;
  out.final_error_m = world.meanError(est);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

bool StudyOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  std::string sub;
  if (trials < 1)
    msg << "--trials must be >= 1, got " << trials;
  else if (first_trial < 0)
    msg << "--first-trial must be >= 0, got " << first_trial;
  else if (first_trial > std::numeric_limits<int>::max() - trials)
    msg << "--first-trial + --trials must stay below " << std::numeric_limits<int>::max()
        << ", got " << first_trial << " + " << trials;
  else if (targets > kMaxStudyTargets)
    msg << "--targets must be at most " << kMaxStudyTargets << " (every target must be visible "
        << "from the start; more rarely fit in the field of view), got " << targets;
  else if (planner.step_m > start_distance_m + cluster_radius_m)
    msg << "--step-mm " << 1e3 * planner.step_m << " is larger than the scene ("
        << 1e3 * (start_distance_m + cluster_radius_m) << " mm from the start to the farthest "
        << "target)";
  else if (planner.step_m * iterations / grid_m > kMaxGridPoints)
    msg << "--step-mm x --iterations (" << planner.step_m * iterations
        << " m of travel) would record more than " << kMaxGridPoints
        << " errors per trial and method (1 mm grid); lower one of them";
  else if (iterations < 1)
    msg << "--iterations must be >= 1, got " << iterations;
  else if (targets < 1)
    msg << "--targets must be >= 1, got " << targets;
  else if (methods.empty())
    msg << "no method given";
  else if (threads < 0)
    msg << "--threads must be >= 0, got " << threads;
  else if (!(start_distance_m > 0.0))
    msg << "start distance must be positive";
  else if (!(cluster_radius_m > 0.0))
    msg << "cluster radius must be positive";
  else if (!(grid_m > 0.0))
    msg << "grid must be positive";
  else if (snapshot_every < 1)
    msg << "snapshot interval must be >= 1";
  else if (!planner.isValid(&sub))
    msg << sub;
  else if (start_distance_m - cluster_radius_m <= planner.rig.fovApexDepth())
    msg << "the cluster must lie in front of the rig at the start";
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

TrialResult runTrial(const StudyOptions& opt, int trial, bool details) {
  TrialResult out;
  out.trial = trial;
  SplitMix64 rng(trialSeed(opt.seed, trial));
  const Vec2 centre = Vec2::Zero();
  const Pose2 start{centre - Vec2(opt.start_distance_m, 0.0), 0.0};
  PointWorld world{opt.planner.rig, opt.planner.noise, {}};
  world.targets = drawTargets(rng, opt.targets, centre, opt.cluster_radius_m, world.rig, start);
  out.targets = world.targets;
  out.methods.resize(opt.methods.size());
  // Gradient methods first: the baselines travel as far as the farther of them.
  double farthest = -1.0;
  for (std::size_t i = 0; i < opt.methods.size(); ++i)
    if (isGradient(opt.methods[i])) {
      out.methods[i] = runMethod(opt, world, start, opt.methods[i], 0.0, details);
      farthest = std::max(farthest, out.methods[i].distance_m);
    }
  const double baseline_step = farthest >= 0.0 ? farthest / opt.iterations : opt.planner.step_m;
  for (std::size_t i = 0; i < opt.methods.size(); ++i)
    if (!isGradient(opt.methods[i]))
      out.methods[i] = runMethod(opt, world, start, opt.methods[i], baseline_step, details);
  return out;
}

std::vector<TrialResult> runStudy(const StudyOptions& opt,
                                  const std::function<void(int, int)>& progress,
                                  const std::atomic<bool>* stop) {
  std::vector<TrialResult> results(opt.trials);
  std::atomic<int> next{0};
  std::mutex progress_mutex;
  int done = 0;
  auto worker = [&] {
    for (int i; !(stop && stop->load()) && (i = next.fetch_add(1)) < opt.trials;) {
      const int trial = opt.first_trial + i;
      results[i] = runTrial(opt, trial, trial == 0);
      if (progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        progress(++done, opt.trials);
      }
    }
  };
  unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::min(opt.trials, opt.threads > 0 ? opt.threads : static_cast<int>(hw));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  // Every trial index handed out ran to the end: the finished ones are a prefix.
  results.resize(static_cast<std::size_t>(std::min(next.load(), opt.trials)));
  return results;
}

double MethodCurve::errorAt(double distance_m, double grid_m) const {
  const auto j = static_cast<std::size_t>(std::floor(distance_m / grid_m + 1e-9));
  if (j >= mean_error.size()) return std::numeric_limits<double>::quiet_NaN();
  return mean_error[j];
}

std::vector<MethodCurve> aggregate(const std::vector<TrialResult>& trials,
                                   const std::vector<Method>& methods) {
  std::vector<MethodCurve> curves(methods.size());
  for (std::size_t m = 0; m < methods.size(); ++m) {
    MethodCurve& c = curves[m];
    c.method = methods[m];
    c.min_g = std::numeric_limits<double>::infinity();
    std::vector<double> sum;
    for (const TrialResult& t : trials) {
      const MethodTrial& r = t.methods.at(m);
      if (r.error_on_grid.size() > sum.size()) {
        sum.resize(r.error_on_grid.size(), 0.0);
        c.trials.resize(r.error_on_grid.size(), 0);
      }
      for (std::size_t j = 0; j < r.error_on_grid.size(); ++j) {
        sum[j] += r.error_on_grid[j];
        ++c.trials[j];
      }
      c.mean_distance_m += r.distance_m;
      c.mean_final_error_m += r.final_error_m;
      c.out_of_view += r.out_of_view;
      c.min_g = std::min(c.min_g, r.min_g);
      c.max_step_m = std::max(c.max_step_m, r.max_step_m);
      c.seconds += r.seconds;
    }
    c.mean_error.resize(sum.size());
    for (std::size_t j = 0; j < sum.size(); ++j) c.mean_error[j] = sum[j] / c.trials[j];
    const double n = static_cast<double>(std::max<std::size_t>(trials.size(), 1));
    c.mean_distance_m /= n;
    c.mean_final_error_m /= n;
  }
  return curves;
}

}  // namespace nbv
