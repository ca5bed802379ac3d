// nbv simulate: the paper's Monte-Carlo study (Sec. V) on point targets.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "nbv/study/point_study_report.hpp"
#include "world_args.hpp"

namespace nbv::app {
namespace {

struct SimulateArgs {
  StudyOptions study;
  std::string methods = "supremum,centroid,circle,straight";
  std::string fusions = "kalman,cells";
  double step_mm = 0.1;
  double sigma_px = 0.25;
  RigArgs rig;
  PlannerModeArgs modes{"paper", "fusion"};
  std::string out;
  std::vector<std::string> merge;
  std::string oracle_objective = "supremum";
  bool force = false, quiet = false;
  bool rho_given = false;  ///< --rho: one barrier weight for every fusion
  std::string world = "ideal";
};

/// --merge: the slices' trials written as one study.
int mergeSlices(const SimulateArgs& a, const std::string& out) {
  std::string why;
  // Checked before --force cleans anything: merging a slice into itself would delete it.
  if (outputHoldsInput("--out", out, a.merge, &why)) return fail("simulate", why, 2);
  // Written into a temporary sibling, moved into place when complete: a refused slice, an error
  // or a signal leaves the previous --out as it was.
  InterruptGuard interrupt;  // a signal from here on leaves --out as it was (exit 130)
  OutputFolder folder;
  if (const int c = folder.open("--out", out, a.force, kStudyOutputs, &why))
    return fail("simulate", why, c);
  if (!mergeStudies(a.merge, folder.path(), &why))
    return fail("simulate", nameOptions(why, {{kNotAStudyFolder,
                                               "--merge takes the --out folders of nbv "
                                               "simulate"}}));
  if (interrupt.flag()) {
    std::cerr << "nbv simulate: interrupted; nothing merged, " << out << " left as it was\n";
    return kExitInterrupted;
  }
  if (!folder.commit(&why)) return fail("simulate", why);
  std::cerr << "nbv simulate: merged " << a.merge.size() << " slices into " << out << "\n";
  std::cout << out << "\n";
  return 0;
}

/// The options into a->study; 0, or the exit code after the message naming the option.
int configureStudy(SimulateArgs* a) {
  std::string why;
  const auto methods = parseMethods(a->methods, &why);
  if (!methods) return fail("simulate", "--methods: " + why, 2);
  a->study.methods = *methods;
  const auto fusions = parseFusions(a->fusions, &why);
  if (!fusions) return fail("simulate", "--fusions: " + why, 2);
  // The point simulator's columns are exact projections (no detector error): a continuous-column
  // fusion would see no error at all, so it is refused rather than reported with zero error.
  for (Fusion f : *fusions)
    if (f == Fusion::Subpixel)
      return fail("simulate",
                  "--fusions: subpixel needs detected columns (nbv run or replay --pixels "
                  "subpixel); the point simulator's columns are exact projections",
                  2);
  a->study.fusions = *fusions;
  if (!a->modes.apply(&a->study.planner, &why)) return fail("simulate", why, 2);
  a->study.rho_by_fusion.clear();
  for (Fusion f : a->study.fusions)
    a->study.rho_by_fusion[f] = a->rho_given ? a->study.planner.flow.rho : defaultRho(f);
  const auto rig = a->rig.resolve(&why);
  // A rig file that cannot be read is a file fault (1); implausible --width etc. a usage error.
  if (!rig) return fail("simulate", why, a->rig.file.empty() ? 2 : 1);
  a->study.planner.rig = *rig;
  a->study.planner.step_m = a->step_mm * 1e-3;
  a->study.planner.noise = PixelNoise{a->sigma_px, a->sigma_px};
  const auto oracle_objective = parseObjective(a->oracle_objective);
  if (!oracle_objective)
    return fail(
        "simulate",
        "--oracle-objective must be supremum or centroid, got '" + a->oracle_objective + "'", 2);
  a->study.planner.oracle_objective = *oracle_objective;
  if (const int c = resolveWorldOption("simulate", a->world, &a->study.world)) return c;
  if (!a->study.isValid(&why))
    return fail("simulate",
                nameOptions(why, {{kStudyTrials, "--trials"},
                                  {kStudyFirstTrial, "--first-trial"},
                                  {kStudyTargets, "--targets"},
                                  {kStudyIterations, "--iterations"},
                                  {kPlannerStep, "--step-mm"},
                                  {kStudyThreads, "--threads"},
                                  {kCellMargin, "--cell-margin-px"}}),
                2);
  return 0;
}

/// The trials, with a progress line, each written by `writer` as it finishes (nothing of them
/// is kept but the curves' sums); fewer than asked when *stop is raised or a write fails.
/// Returns how many ran; *wall: their time.
int runTrials(const SimulateArgs& a, StudyWriter* writer, const std::atomic<bool>* stop,
              double* wall) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  ProgressLine progress(a.quiet);
  const int ran = runStudy(
      a.study, [writer](TrialResult&& t) { return writer->add(t); },
      [&](int done, int total) {
        const double s = elapsed();
        char line[160];
        std::snprintf(line, sizeof line, "nbv simulate: %d/%d trials, %.1f s elapsed, %.1f s left",
                      done, total, s, s / done * (total - done));
        progress.update(line);
      },
      stop);
  progress.finish();
  *wall = elapsed();
  return ran;
}

/// The table of the curves on stderr: errors at 2.5, 5, 15 cm and at the end, NEES, sets.
void printCurves(const std::vector<MethodCurve>& curves, double grid_m) {
  std::fprintf(stderr, "%-9s %-6s %10s %10s %10s %10s %8s %8s %8s %8s\n", "method", "fusion",
               "@2.5cm[mm]", "@5cm[mm]", "@15cm[mm]", "final[mm]", "dist[m]", "NEES@15", "NEESend",
               "inside");
  for (const MethodCurve& c : curves) {
    const CheckpointStats& c15 = c.checkpoints[2];
    const CheckpointStats& end = c.checkpoints.back();
    std::fprintf(stderr, "%-9s %-6s %10.4f %10.4f %10.4f %10.4f %8.3f %8.2f %8.2f",
                 toString(c.method), toString(c.fusion), 1e3 * c.errorAt(0.025, grid_m),
                 1e3 * c.errorAt(0.05, grid_m), 1e3 * c.errorAt(0.15, grid_m),
                 1e3 * c.mean_final_error_m, c.mean_distance_m,
                 c15.targets ? c15.mean_nees : std::nan(""), end.mean_nees);
    if (end.frac_contains >= 0)
      std::fprintf(stderr, " %7.1f%%\n", 100.0 * end.frac_contains);
    else
      std::fprintf(stderr, " %8s\n", "-");
  }
}

int runSimulate(SimulateArgs a) {
  std::string why;
  const std::string out = a.out.empty() ? newOutputDir("simulate") : a.out;
  if (!a.merge.empty()) return mergeSlices(a, out);
  if (const int c = configureStudy(&a)) return c;
  if (!a.study.world.isIdeal() && !a.quiet)
    std::cerr << "nbv simulate: world " << a.study.world.name << " (seed " << a.study.world.seed
              << "): its calibration and odometry errors; its sensor model needs images (run, "
                 "study)\n";
  // The trials are streamed to the files as they finish (StudyWriter): memory does not grow
  // with --trials.
  OutputFolder folder;
  if (const int c = folder.open("--out", out, a.force, kStudyOutputs, &why))
    return fail("simulate", why, c);
  InterruptGuard interrupt;  // also over the writing: a signal then does not cut it short
  StudyWriter writer(folder.path(), a.study);
  if (!writer.open(&why)) return fail("simulate", why);
  double wall = 0.0;
  const int ran = runTrials(a, &writer, &interrupt.flag(), &wall);
  const bool stopped = ran < a.study.trials;
  if (stopped && interrupt.flag()) {
    std::fprintf(stderr, "\nnbv simulate: interrupted after %d of %d trials; writing them\n", ran,
                 a.study.trials);
    if (ran == 0) {
      std::fprintf(stderr, "nbv simulate: no trial finished, nothing written\n");
      return kExitInterrupted;
    }
  }
  if (stopped) a.study.trials = ran;  // the slice actually run
  if (!writer.finish(a.study, wall, stopped, &why) || !folder.commit(&why))
    return fail("simulate", why);
  printCurves(writer.curves(), a.study.grid_m);
  std::fprintf(stderr, "nbv simulate: %d trials in %.2f s, results in %s\n", a.study.trials, wall,
               out.c_str());
  if (stopped)
    std::fprintf(stderr,
                 "nbv simulate: to complete the study run --first-trial %d with the remaining "
                 "trials and --merge the two folders\n",
                 a.study.first_trial + a.study.trials);
  std::cout << out << "\n";
  return stopped ? kExitInterrupted : 0;
}

}  // namespace

void addSimulateCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<SimulateArgs>();
  auto* sub = app.add_subcommand("simulate",
                                 "The paper's Monte-Carlo study (Sec. V): point targets, "
                                 "supremum and centroid objectives against the baselines");
  StudyOptions& s = args->study;
  sub->add_option("--trials", s.trials, "Trials (random target clusters)")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxCount));
  sub->add_option("--first-trial", s.first_trial,
                  "Index of the first trial: run a slice of a larger study")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxFirstIndex));
  sub->add_option("--iterations", s.iterations, "Observations per trial after the first")
      ->capture_default_str()
      ->check(inIntRange(1, 10 * kMaxCount));
  sub->add_option("--seed", s.seed, "Seed of the target layouts")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxSeed));
  sub->add_option("--methods", args->methods,
                  "Comma-separated: supremum, centroid, circle, straight, oracle")
      ->capture_default_str();
  sub->add_option("--fusions", args->fusions,
                  "Comma-separated fusions, each driving its own trajectories: kalman (the "
                  "paper's filter), cells (quantization-cell intersection)")
      ->capture_default_str();
  sub->add_option("--fusion", args->fusions, "One fusion only (kalman or cells): --fusions X");
  sub->add_option("--cell-margin-px", s.cells.margin_px,
                  "Cells: widen each pixel column by this much on both sides [px] (0: exact "
                  "quantization)")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx));
  sub->add_option("--targets", s.targets, "Targets per trial")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxStudyTargets));
  sub->add_option("--step-mm", args->step_mm, "Most travel between observations [mm]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxStepMm, true));
  sub->add_option("--sigma-px", args->sigma_px, "Pixel noise sigma of Q [px]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx, true));
  auto* rho = sub->add_option("--rho", s.planner.flow.rho,
                              "Field-of-view barrier weight (eq. 13) for every fusion (default: "
                              "per fusion, see the README; the paper's is 1e-5)")
                  ->check(inRange(0.0, kMaxRho));
  sub->add_option("--oracle-objective", args->oracle_objective,
                  "Objective the oracle minimizes: supremum or centroid")
      ->capture_default_str();
  sub->add_option("--threads", s.threads, "Worker threads (0: all cores)")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxWorkerThreads));
  sub->add_option("--out", args->out, "Output folder (default: a new folder under out/)")
      ->check(kNonEmptyPath);
  sub->add_flag("--force", args->force,
                "Write into an existing non-empty --out, removing nbv's earlier outputs there");
  sub->add_flag("--quiet", args->quiet, "No progress line");
  addWorldOption(sub, &args->world);
  sub->add_option("--merge", args->merge,
                  "Merge the outputs of slices (folders written by --out) instead of running")
      ->expected(1, -1);
  args->rig.add(sub);
  args->modes.add(sub);
  sub->callback([args, exit_code, rho] {
    args->rho_given = rho->count() > 0;
    *exit_code = runSimulate(*args);
  });
}

}  // namespace nbv::app
