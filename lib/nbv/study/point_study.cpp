#include "nbv/study/point_study.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

namespace nbv {
namespace {

bool isGradient(Method m) {
  return objectiveOf(m).has_value();
}

double minTrueConstraint(const StereoRig& rig, const Pose2& pose, const std::vector<Vec2>& xs) {
  double gmin = std::numeric_limits<double>::infinity();
  const Mat2 R = pose.R_CtoG();  // one rotation for every target
  for (const Vec2& x : xs) gmin = std::min(gmin, signedFovConstraint(rig, pose, R, x));
  return gmin;
}

CheckpointEstimates checkpoint(const std::string& label, double s, const PointWorld& world,
                               const FusionMap& fusion, const std::vector<TargetEstimate>& est) {
  CheckpointEstimates c;
  c.label = label;
  c.distance_m = s;
  c.targets = est;
  c.area_m2.assign(est.size(), std::numeric_limits<double>::quiet_NaN());
  c.contains_truth.assign(est.size(), -1);
  for (std::size_t i = 0; i < est.size(); ++i)
    if (const auto set = fusion.setOf(static_cast<int>(i))) {
      c.area_m2[i] = set->area_m2;
      c.contains_truth[i] = set->contains(world.targets[i]) ? 1 : 0;
    }
  return c;
}

void recordSets(const FusionMap& fusion, std::size_t n, MethodTrial* out) {
  if (fusion.kind() == Fusion::Kalman) return;
  std::vector<std::vector<Vec2>> sets(n);
  for (std::size_t i = 0; i < n; ++i)
    if (const auto set = fusion.setOf(static_cast<int>(i))) sets[i] = set->polygon;
  out->snapshot_sets.push_back(std::move(sets));
}

MethodTrial runMethod(const StudyOptions& opt, const PointWorld& world, const Pose2& start,
                      Method method, Fusion fusion_kind, double baseline_step, bool details) {
  // The estimator and the planner see `pose`, the odometry's; the targets are imaged from
  // `true_pose`, where the commanded motion really took the rig (the same without a world).
  std::optional<OdometryExecutor> odometry;
  if (world.realization && !opt.world.odometryIdeal())
    odometry.emplace(opt.world.odometry, *world.realization);
  const auto t0 = std::chrono::steady_clock::now();
  PlannerOptions popt = opt.planner;
  popt.baseline_step_m = baseline_step;
  popt.flow.rho = opt.rhoFor(fusion_kind);
  const auto planner = makePlanner(method, popt);
  const auto fusion =
      makeFusion(fusion_kind, world.rig, opt.cells, DetectorNoise{}, opt.planner.noise);
  MethodTrial out;
  out.method = method;
  out.fusion = fusion_kind;
  const std::size_t n = world.targets.size();
  std::vector<TargetEstimate> est(n);
  Pose2 pose = start, true_pose = start;
  const auto& checkpoints = studyCheckpoints();
  std::size_t next_checkpoint = 0;
  out.out_of_view += world.observeAndFuse(true_pose, pose, fusion.get(), &est);
  out.min_g = minTrueConstraint(world.imagingRig(), true_pose, world.targets);
  double s = 0.0;
  out.error_on_grid.reserve(256);
  out.error_on_grid.push_back(world.meanError(est));
  if (details) {
    out.trajectory.reserve(opt.iterations + 1);
    out.trajectory.push_back(pose);
    out.snapshots.emplace_back(0, est);
    recordSets(*fusion, n, &out);
  }
  for (int k = 1; k <= opt.iterations; ++k) {
    const PlanResult plan = planner->plan(pose, est, fusion.get());
    const double travel = (plan.pose.r - pose.r).norm();
    out.max_step_m = std::max(out.max_step_m, travel);
    true_pose = odometry ? odometry->execute(true_pose, pose, plan.pose) : plan.pose;
    pose = plan.pose;
    s += travel;
    out.out_of_view += world.observeAndFuse(true_pose, pose, fusion.get(), &est);
    for (; next_checkpoint + 1 < checkpoints.size() && s >= checkpoints[next_checkpoint].distance_m;
         ++next_checkpoint)
      out.checkpoints.push_back(
          checkpoint(checkpoints[next_checkpoint].label, s, world, *fusion, est));
    out.min_g =
        std::min(out.min_g, minTrueConstraint(world.imagingRig(), true_pose, world.targets));
    const double err = world.meanError(est);
    while (static_cast<double>(out.error_on_grid.size()) * opt.grid_m <= s)
      out.error_on_grid.push_back(err);
    if (details) {
      out.trajectory.push_back(pose);
      if (k % opt.snapshot_every == 0 || k == opt.iterations) {
        out.snapshots.emplace_back(k, est);
        recordSets(*fusion, n, &out);
      }
    }
  }
  out.error_on_grid.shrink_to_fit();  // kept until the reports: no reserve left over per trial
  out.distance_m = s;
  out.final_error_m = world.meanError(est);
  out.checkpoints.push_back(checkpoint(checkpoints.back().label, s, world, *fusion, est));
  for (std::size_t i = 0; i < n; ++i)
    if (const auto set = fusion->setOf(static_cast<int>(i)))
      out.empty_recoveries += set->empty_recoveries;
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace

const std::vector<Checkpoint>& studyCheckpoints() {
  static const std::vector<Checkpoint> c{{"0.01", 0.01},
                                         {"0.05", 0.05},
                                         {"0.15", 0.15},
                                         {"end", std::numeric_limits<double>::infinity()}};
  return c;
}

bool StudyOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  std::string sub;
  if (trials < 1)
    msg << kStudyTrials << " must be >= 1, got " << trials;
  else if (first_trial < 0)
    msg << kStudyFirstTrial << " must be >= 0, got " << first_trial;
  else if (first_trial > std::numeric_limits<int>::max() - trials)
    msg << kStudyFirstTrial << " + " << kStudyTrials << " must stay below "
        << std::numeric_limits<int>::max() << ", got " << first_trial << " + " << trials;
  else if (targets > kMaxStudyTargets)
    msg << kStudyTargets << " must be at most " << kMaxStudyTargets
        << " (every target must be visible from the start; more rarely fit in the field of "
        << "view), got " << targets;
  else if (planner.step_m > start_distance_m + cluster_radius_m)
    msg << kPlannerStep << ", " << 1e3 * planner.step_m << " mm, is larger than the scene ("
        << 1e3 * (start_distance_m + cluster_radius_m) << " mm from the start to the farthest "
        << "target)";
  else if (!(grid_m > 0.0) || !std::isfinite(grid_m))
    msg << "the error grid (grid_m) must be positive, got " << grid_m;
  else if (planner.step_m * iterations / grid_m > kMaxGridPoints)
    msg << kPlannerStep << " times " << kStudyIterations << " (" << planner.step_m * iterations
        << " m of travel) would record more than " << kMaxGridPoints
        << " errors per trial and method (1 mm grid); lower one of them";
  else if (iterations < 1)
    msg << kStudyIterations << " must be >= 1, got " << iterations;
  else if (targets < 1)
    msg << kStudyTargets << " must be >= 1, got " << targets;
  else if (methods.empty())
    msg << "no method given";
  else if (fusions.empty())
    msg << "no fusion given";
  else if (!cells.isValid(&sub))
    msg << sub;
  else if (const auto bad = std::find_if(
               rho_by_fusion.begin(), rho_by_fusion.end(),
               [](const auto& r) { return !(r.second >= 0.0) || !std::isfinite(r.second); });
           bad != rho_by_fusion.end())
    msg << "rho must be finite and >= 0, got " << bad->second << " (" << toString(bad->first)
        << " fusion)";
  else if (threads < 0)
    msg << kStudyThreads << " must be >= 0, got " << threads;
  else if (!(start_distance_m > 0.0))
    msg << "start distance must be positive";
  else if (!(cluster_radius_m > 0.0))
    msg << "cluster radius must be positive";
  else if (snapshot_every < 1)
    msg << "snapshot interval must be >= 1";
  else if (!planner.isValid(&sub))
    msg << sub;
  else if (!world.isValid(&sub))
    msg << "world " << world.name << ": " << sub;
  else if (start_distance_m - cluster_radius_m <= planner.rig.fovApexDepth())
    msg << "the cluster must lie in front of the rig at the start";
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

double StudyOptions::estimatedBytes(int trial_count) const {
  // Per trial and (method, fusion): the errors on the grid (the travel over grid_m, at most
  // step_m per iteration), the checkpoints' estimates of every target and the row's own data;
  // measured about 0.85 kB per row at 4 targets and 10 iterations (this errs high).
  const double rows = static_cast<double>(methods.size() * fusions.size());
  const double grid = std::min(planner.step_m * iterations / grid_m, double{kMaxGridPoints}) + 2.0;
  const double per_row = 8.0 * grid + 200.0 * targets + 512.0;
  return static_cast<double>(trial_count) * rows * per_row;
}

std::optional<WorldRealization> trialWorld(const StudyOptions& opt, int trial) {
  if (opt.world.isIdeal()) return std::nullopt;
  return realizeWorld(opt.world, opt.planner.rig, static_cast<std::uint64_t>(trial));
}

TrialResult runTrial(const StudyOptions& opt, int trial, bool details) {
  TrialResult out;
  out.trial = trial;
  SplitMix64 rng(trialSeed(opt.seed, trial));
  const Vec2 centre = Vec2::Zero();
  const Pose2 start{centre - Vec2(opt.start_distance_m, 0.0), 0.0};
  PointWorld world{opt.planner.rig, opt.planner.noise, {}, trialWorld(opt, trial)};
  world.targets = drawTargets(rng, opt.targets, centre, opt.cluster_radius_m, world.rig, start);
  out.targets = world.targets;
  const std::size_t nm = opt.methods.size();
  out.methods.resize(opt.fusions.size() * nm);
  for (std::size_t f = 0; f < opt.fusions.size(); ++f) {
    MethodTrial* row = &out.methods[f * nm];
    // Gradient methods first: the baselines travel as far as the farther of them.
    double farthest = -1.0;
    for (std::size_t i = 0; i < nm; ++i)
      if (isGradient(opt.methods[i])) {
        row[i] = runMethod(opt, world, start, opt.methods[i], opt.fusions[f], 0.0, details);
        farthest = std::max(farthest, row[i].distance_m);
      }
    const double baseline_step = farthest >= 0.0 ? farthest / opt.iterations : opt.planner.step_m;
    for (std::size_t i = 0; i < nm; ++i)
      if (!isGradient(opt.methods[i]))
        row[i] =
            runMethod(opt, world, start, opt.methods[i], opt.fusions[f], baseline_step, details);
  }
  return out;
}

int runStudy(const StudyOptions& opt, const std::function<bool(TrialResult&&)>& on_trial,
             const std::function<void(int, int)>& progress, const std::atomic<bool>* stop) {
  unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads = std::min(opt.trials, opt.threads > 0 ? opt.threads : static_cast<int>(hw));
  // Finished trials wait here for the earlier ones still running, then go to on_trial in order.
  // A worker does not start a trial more than `window` past the first not yet handed over, so
  // what waits stays a few trials per thread.
  const int window = 4 * std::max(threads, 1);
  std::map<int, TrialResult> waiting;
  std::mutex mutex;
  std::condition_variable handed_over;
  int next = 0, emitted = 0, done = 0;
  bool refused = false;  // on_trial returned false: no new trial starts
  auto worker = [&] {
    for (;;) {
      int i = 0;
      {
        std::unique_lock<std::mutex> lock(mutex);
        if ((stop && stop->load()) || refused || next >= opt.trials) return;
        i = next++;
        // Every index handed out runs to the end (the trials that ran are a prefix); the first
        // not handed over is running, so this wait ends.
        handed_over.wait(lock, [&] { return i < emitted + window; });
      }
      const int trial = opt.first_trial + i;
      TrialResult result = runTrial(opt, trial, trial == 0);
      std::lock_guard<std::mutex> lock(mutex);
      waiting.emplace(i, std::move(result));
      for (auto it = waiting.begin(); it != waiting.end() && it->first == emitted;
           it = waiting.erase(it)) {
        if (!refused && !on_trial(std::move(it->second))) refused = true;
        ++emitted;
      }
      handed_over.notify_all();
      if (progress) progress(++done, opt.trials);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  return emitted;
}

std::vector<TrialResult> runStudy(const StudyOptions& opt,
                                  const std::function<void(int, int)>& progress,
                                  const std::atomic<bool>* stop) {
  std::vector<TrialResult> results;
  runStudy(
      opt,
      [&results](TrialResult&& t) {
        results.push_back(std::move(t));
        return true;
      },
      progress, stop);
  return results;
}

double MethodCurve::errorAt(double distance_m, double grid_m) const {
  const auto j = static_cast<std::size_t>(std::floor(distance_m / grid_m + 1e-9));
  if (j >= mean_error.size()) return std::numeric_limits<double>::quiet_NaN();
  return mean_error[j];
}

namespace {

// Adds one trial's checkpoint estimates (errors, NEES, set containment) against its truth.
void addCheckpoints(const MethodTrial& r, const std::vector<Vec2>& truth, MethodCurve* c,
                    CheckpointSets* sets) {
  const auto& labels = studyCheckpoints();
  for (const CheckpointEstimates& ce : r.checkpoints) {
    std::size_t k = 0;
    while (k < labels.size() && labels[k].label != ce.label) ++k;
    if (k == labels.size()) continue;
    CheckpointStats& cs = c->checkpoints[k];
    for (std::size_t i = 0; i < ce.targets.size() && i < truth.size(); ++i) {
      const Vec2 e = ce.targets[i].mean - truth[i];
      const double q = nees(e, ce.targets[i].cov);
      ++cs.targets;
      cs.mean_error_m += e.norm();
      cs.mean_sqrt_trace_m += std::sqrt(std::max(ce.targets[i].cov.trace(), 0.0));
      if (std::isnan(q)) {
        ++cs.nees_undefined;
      } else {
        cs.mean_nees += q;
        if (q > kNeesBound) cs.frac_nees_above += 1.0;
      }
      if (i < ce.contains_truth.size() && ce.contains_truth[i] >= 0) {
        ++sets->with_sets[k];
        sets->contained[k] += ce.contains_truth[i];
        sets->area[k] += ce.area_m2[i];
      }
    }
  }
}

// Sums to means: per target, per defined NEES and per closed set.
void finishCheckpoints(const CheckpointSets& sets, MethodCurve* c) {
  for (std::size_t k = 0; k < c->checkpoints.size(); ++k) {
    CheckpointStats& cs = c->checkpoints[k];
    const int defined = cs.targets - cs.nees_undefined;
    if (cs.targets > 0) {
      cs.mean_error_m /= cs.targets;
      cs.mean_sqrt_trace_m /= cs.targets;
    }
    if (defined > 0) {
      cs.mean_nees /= defined;
      cs.frac_nees_above /= defined;
    }
    if (sets.with_sets[k] > 0) {
      cs.frac_contains = static_cast<double>(sets.contained[k]) / sets.with_sets[k];
      cs.mean_area_m2 = sets.area[k] / sets.with_sets[k];
    }
  }
}

}  // namespace

CurveAccumulator::CurveAccumulator(const StudyOptions& opt) : methods_(opt.methods.size()) {
  const auto& labels = studyCheckpoints();
  curves_.resize(opt.fusions.size() * methods_);
  sums_.resize(curves_.size());
  for (std::size_t m = 0; m < curves_.size(); ++m) {
    MethodCurve& c = curves_[m];
    c.method = opt.methods[m % methods_];
    c.fusion = opt.fusions[m / methods_];
    c.checkpoints.resize(labels.size());
    for (std::size_t k = 0; k < labels.size(); ++k) c.checkpoints[k].label = labels[k].label;
    c.min_g = std::numeric_limits<double>::infinity();
    sets_.emplace_back(labels.size());
  }
}

void CurveAccumulator::add(const TrialResult& t) {
  ++trials_;
  for (std::size_t m = 0; m < curves_.size(); ++m) {
    MethodCurve& c = curves_[m];
    std::vector<double>& sum = sums_[m];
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
    c.empty_recoveries += r.empty_recoveries;
    addCheckpoints(r, t.targets, &c, &sets_[m]);
  }
}

std::vector<MethodCurve> CurveAccumulator::curves() const {
  std::vector<MethodCurve> curves = curves_;
  for (std::size_t m = 0; m < curves.size(); ++m) {
    MethodCurve& c = curves[m];
    const std::vector<double>& sum = sums_[m];
    finishCheckpoints(sets_[m], &c);
    c.mean_error.resize(sum.size());
    for (std::size_t j = 0; j < sum.size(); ++j) c.mean_error[j] = sum[j] / c.trials[j];
    const double n = static_cast<double>(std::max<std::size_t>(trials_, 1));
    c.mean_distance_m /= n;
    c.mean_final_error_m /= n;
  }
  return curves;
}

std::vector<MethodCurve> aggregate(const std::vector<TrialResult>& trials,
                                   const StudyOptions& opt) {
  CurveAccumulator acc(opt);
  for (const TrialResult& t : trials) acc.add(t);
  return acc.curves();
}

}  // namespace nbv
