// The paper's Monte-Carlo study (Sec. V): random target clusters, each localized by every method
// from the same start, the per-target error recorded against the distance traveled.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "nbv/filter/fusion.hpp"
#include "nbv/planning/planner.hpp"
#include "nbv/sim/point_world.hpp"

namespace nbv {

/// Most targets per trial (drawTargets redraws until all are visible from the start, which
/// becomes ever less likely: 200 take seconds, 1000 never finish).
constexpr int kMaxStudyTargets = 200;
/// Most grid points (error_on_grid entries) a trial's method may record: bounds trials/errors.csv.
constexpr double kMaxGridPoints = 1e5;
/// Most memory (bytes, StudyOptions::estimatedBytes) the trials of a --merge may take (it reads
/// every slice's trials back before writing them): a larger merge is refused up front rather
/// than grow past it (about 140000 trials of the default configuration). A run of simulate
/// streams its trials (StudyWriter) and has no such limit.
constexpr double kMaxStudyBytes = 1.5e9;

/// How StudyOptions::isValid names its values in messages ("the number of trials must be >= 1,
/// got 0"): phrases an application can follow with the option that sets each value.
constexpr const char* kStudyTrials = "the number of trials";
constexpr const char* kStudyFirstTrial = "the first trial";
constexpr const char* kStudyTargets = "the number of targets";
constexpr const char* kStudyIterations = "the number of iterations";
constexpr const char* kStudyThreads = "the number of threads";

struct StudyOptions {
  int trials = 100;        ///< trials in this run
  int first_trial = 0;     ///< index of the first (slices of a study share per-trial seeds)
  int iterations = 10000;  ///< iterations of Algorithm 1 per trial (observations after the first)
  int targets = 4;
  std::uint64_t seed = 1;
  std::vector<Method> methods{Method::Supremum, Method::Centroid, Method::Circle, Method::Straight};
  /// Each fusion drives its own trajectories: every method runs once per fusion.
  std::vector<Fusion> fusions{Fusion::Kalman, Fusion::Cells};
  CellOptions cells;       ///< margin 0: the point targets are quantized exactly
  PlannerOptions planner;  ///< rig, pixel noise, step (0.1 mm), rho, oracle search
  /// Barrier weight (eq. 13) per fusion; a fusion missing here uses planner.flow.rho.
  std::map<Fusion, double> rho_by_fusion;
  double rhoFor(Fusion f) const {
    const auto it = rho_by_fusion.find(f);
    return it == rho_by_fusion.end() ? planner.flow.rho : it->second;
  }
  double start_distance_m = 1.5;  ///< the camera starts this far west of the cluster centre
  double cluster_radius_m = 1.0;  ///< targets uniform in this disc
  int threads = 0;                ///< 0: all cores
  double grid_m = 1e-3;           ///< error_vs_distance grid (1 mm)
  int snapshot_every = 750;       ///< estimates kept for Fig. 5 every this many observations
  /// The world's error sources (lib/doc/world.md): each trial draws its true rig and odometry
  /// drift from it (scene seed = trial index). Ideal: the paper's world, today's outputs.
  World world;
  bool isValid(std::string* why = nullptr) const;
  /// About the memory (bytes) `trial_count` trials of these options hold when kept until their
  /// reports are written (--merge keeps every trial it reads; simulate streams them).
  double estimatedBytes(int trial_count) const;
};

/// Checkpoints of the consistency report (metres traveled; "end" after the last observation).
struct Checkpoint {
  std::string label;  ///< "0.01", "0.05", "0.15" or "end"
  double distance_m = 0;
};
const std::vector<Checkpoint>& studyCheckpoints();

/// The estimates of one method and fusion when a checkpoint was reached.
struct CheckpointEstimates {
  std::string label;
  double distance_m = 0;                ///< traveled when recorded
  std::vector<TargetEstimate> targets;  ///< per target
  std::vector<double> area_m2;          ///< the set's area (NaN: the fusion has no set)
  std::vector<int> contains_truth;      ///< 1/0, -1: the fusion has no set
};

/// One method with one fusion in one trial.
struct MethodTrial {
  Method method = Method::Supremum;
  Fusion fusion = Fusion::Kalman;
  std::vector<CheckpointEstimates> checkpoints;  ///< those reached, then "end"
  int empty_recoveries = 0;                      ///< cells: over all targets
  std::vector<double> error_on_grid;  ///< [j]: mean target error once j * grid_m was traveled
  double distance_m = 0;              ///< total camera travel
  double final_error_m = 0;
  long out_of_view = 0;   ///< (observation, target) pairs that could not be measured
  double min_g = 0;       ///< min over observations and true targets of g_i (eq. 12)
  double max_step_m = 0;  ///< largest travel between two observations
  double seconds = 0;     ///< wall time of this method in this trial
  // Recorded for the trials asked for in detail (the first of a study):
  std::vector<Pose2> trajectory;  ///< pose at every observation
  std::vector<std::pair<int, std::vector<TargetEstimate>>> snapshots;  ///< (k, estimates)
  /// Set fusions: snapshot_sets[s][i] is target i's polygon at snapshots[s] (global frame).
  std::vector<std::vector<std::vector<Vec2>>> snapshot_sets;
};

struct TrialResult {
  int trial = 0;
  std::vector<Vec2> targets;  ///< ground truth
  /// For each fusion (StudyOptions::fusions order) each method (StudyOptions::methods order):
  /// index fusion_index * methods.size() + method_index.
  std::vector<MethodTrial> methods;
};

/// Trial `trial`'s draw of options.world around the planner's rig (deterministic in the world's
/// seed and the trial index); std::nullopt for the ideal world.
std::optional<WorldRealization> trialWorld(const StudyOptions& options, int trial);

/// Runs one trial. The baselines travel, per observation, the farther gradient method's total
/// distance (with the same fusion) divided by the iterations (Sec. V); without a gradient method,
/// the step.
TrialResult runTrial(const StudyOptions& options, int trial, bool details);

/// Runs trials first_trial .. first_trial + trials - 1 on `threads` threads; results sorted by
/// trial, identical whatever the thread count. progress(done, total) is called from workers,
/// serialized. When *stop becomes true no new trial starts and those running finish, so the
/// results are the trials first_trial .. first_trial + k - 1 for some k <= trials (a slice that
/// merges with a rerun of the rest).
std::vector<TrialResult> runStudy(const StudyOptions& options,
                                  const std::function<void(int, int)>& progress = {},
                                  const std::atomic<bool>* stop = nullptr);
/// The same, each finished trial handed to on_trial in trial order (serialized, from the worker
/// that completes it) instead of kept: memory independent of the number of trials (at most a
/// few trials per thread wait for an earlier one). Returns how many trials ran (a prefix, as
/// above); stops starting trials once on_trial returns false.
int runStudy(const StudyOptions& options, const std::function<bool(TrialResult&&)>& on_trial,
             const std::function<void(int, int)>& progress, const std::atomic<bool>* stop);

/// Consistency of one method and fusion at one checkpoint, over the trials' targets.
struct CheckpointStats {
  std::string label;
  int targets = 0;               ///< (trial, target) pairs that reached the checkpoint
  double mean_error_m = 0;       ///< mean |x_hat - x|
  double mean_nees = 0;          ///< mean e^T P^-1 e (2 DOF; the chi-square mean is 2)
  double frac_nees_above = 0;    ///< fraction with NEES > 7.38 (the 97.5% chi-square(2) bound)
  double frac_contains = -1;     ///< fraction whose set contains the truth (-1: no sets)
  double mean_area_m2 = -1;      ///< mean set area (-1: no sets)
  double mean_sqrt_trace_m = 0;  ///< mean sqrt(tr P)
  int nees_undefined = 0;        ///< targets whose covariance was not positive definite
};

/// Per-method averages over trials, in trial order (so slices merged give the same numbers).
struct MethodCurve {
  Method method = Method::Supremum;
  Fusion fusion = Fusion::Kalman;
  std::vector<CheckpointStats> checkpoints;  ///< studyCheckpoints() order
  long empty_recoveries = 0;
  std::vector<double> mean_error;  ///< on the grid, over the trials that traveled that far
  std::vector<int> trials;         ///< how many trials reached each grid distance
  double mean_distance_m = 0, mean_final_error_m = 0, min_g = 0, max_step_m = 0, seconds = 0;
  long out_of_view = 0;
  /// Mean error at a distance (the grid point at or below it); NaN where no trial got there.
  double errorAt(double distance_m, double grid_m) const;
};
/// The closed-set counts of one curve's checkpoints (cells only), studyCheckpoints() order.
struct CheckpointSets {
  std::vector<int> with_sets, contained;
  std::vector<double> area;
  explicit CheckpointSets(std::size_t n) : with_sets(n, 0), contained(n, 0), area(n, 0.0) {}
};

/// The curves of a study built one trial at a time, in trial order (the sums run in the same
/// order as over a vector of every trial, so the curves are bit for bit aggregate()'s): what a
/// study that streams its trials to disk keeps of them.
class CurveAccumulator {
 public:
  explicit CurveAccumulator(const StudyOptions& options);
  void add(const TrialResult& trial);
  std::size_t trials() const { return trials_; }
  /// One curve per (fusion, method), TrialResult::methods order, over the trials added so far.
  std::vector<MethodCurve> curves() const;

 private:
  std::size_t methods_ = 0, trials_ = 0;
  std::vector<MethodCurve> curves_;        ///< sums until curves()
  std::vector<std::vector<double>> sums_;  ///< per curve: error sums on the grid
  std::vector<CheckpointSets> sets_;       ///< per curve
};

/// One curve per (fusion, method), TrialResult::methods order.
std::vector<MethodCurve> aggregate(const std::vector<TrialResult>& trials,
                                   const StudyOptions& options);

}  // namespace nbv
