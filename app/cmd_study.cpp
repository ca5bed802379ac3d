// nbv study: the rendered study: the paper's study design (random layouts, every method, every
// fusion driving) run through the closed loop of nbv run (render + detect).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/study/rendered_study_report.hpp"
#include "world_args.hpp"

namespace nbv::app {
namespace {
namespace fs = std::filesystem;

struct StudyArgs {
  RenderedStudyOptions study;
  std::string methods = "supremum,centroid,circle,straight";
  std::string fusions = "kalman,cells,subpixel";
  SessionArgs session;  ///< the estimation options of nbv run (method and fusion set per run)
  std::vector<std::string> merge;
  std::vector<std::string> scene_files;  ///< --scene: instead of random layouts
  bool first_scene_given = false, scenes_given = false;
  std::string world = "ideal";
};

const std::vector<std::string> kRenderedStudyOutputs{
    "error_vs_frames.csv", "error_vs_distance.csv", "per_scene.csv",
    "summary.json",        "timing.json",           "fig_error_vs_*.png",
    "raw/*.csv",           "raw/study.json",        "raw/world.json",
    "bundle.csv",          "bundle_per_scene.csv"};

int mergeSlices(const StudyArgs& a, const std::string& out) {
  std::string why;
  // Checked before anything is written: merging a slice into itself would replace it.
  if (outputHoldsInput("--out", out, a.merge, &why)) return fail("study", why, 2);
  InterruptGuard interrupt;  // a signal from here on leaves --out as it was (exit 130)
  OutputFolder folder;
  if (const int c = folder.open("--out", out, a.session.force, kRenderedStudyOutputs, &why))
    return fail("study", why, c);
  if (!mergeRenderedStudies(a.merge, folder.path(), &why))
    return fail("study", nameOptions(why, {{kNotARenderedStudyFolder,
                                            "--merge takes the --out folders of nbv study"}}));
  if (interrupt.flag()) {
    std::cerr << "nbv study: interrupted; nothing merged, " << out << " left as it was\n";
    return kExitInterrupted;
  }
  if (!folder.commit(&why)) return fail("study", why);
  std::cerr << "nbv study: merged " << a.merge.size() << " slices into " << out << "\n";
  std::cout << out << "\n";
  return 0;
}

/// The options into a->study (one session per driving fusion); 0, or the exit code after the
/// message naming the option.
int configureStudy(StudyArgs* a, const std::string& scratch) {
  std::string why;
  const auto methods = parseMethods(a->methods, &why);
  if (!methods) return fail("study", "--methods: " + why, 2);
  a->study.methods = *methods;
  const auto fusions = parseFusions(a->fusions, &why);
  if (!fusions) return fail("study", "--fusions: " + why, 2);
  a->study.fusions = *fusions;
  if (!parsePixels(a->session.pixels))
    return fail("study", "--pixels: unknown '" + a->session.pixels + "' (known: integer, subpixel)",
                2);
  bool noise_used = false;
  a->study.sessions.clear();
  for (Fusion f : a->study.fusions) {
    // The subpixel fusion reads the continuous columns; kalman and cells take --pixels.
    SessionArgs s = a->session;
    s.fusion = toString(f);
    if (f == Fusion::Subpixel) s.pixels = toString(Pixels::Subpixel);
    if (s.pixels != toString(Pixels::Subpixel)) s.noise.clear();
    noise_used = noise_used || !s.noise.empty();
    s.out = scratch;  // replaced per run
    SessionOptions so;
    if (!s.apply("study", &so, &why)) return fail("study", why, s.file_error ? 1 : 2);
    so.rig = paperBaseScene().rig;
    a->study.sessions[f] = so;
  }
  if (!a->session.noise.empty() && !noise_used)
    return fail("study",
                "--noise " + a->session.noise +
                    ": used only by the subpixel fusion (give --fusions with subpixel or "
                    "--pixels subpixel)",
                2);
  a->study.scratch_dir = scratch;
  if (const int c = resolveWorldOption("study", a->world, &a->study.world)) return c;
  a->study.scene_list.clear();
  a->study.scene_names.clear();
  for (const std::string& path : a->scene_files) {
    auto scene = loadScene(path, &why);
    if (!scene) return fail("study", "--scene: " + why);
    a->study.scene_list.push_back(std::move(*scene));
    a->study.scene_names.push_back(fs::path(path).filename().string());
  }
  if (!a->scene_files.empty()) {  // the whole list unless a range is given
    if (!a->first_scene_given) a->study.first_scene = 0;
    if (!a->scenes_given)
      a->study.scenes = static_cast<int>(a->scene_files.size()) - a->study.first_scene;
  }
  if (!a->study.isValid(&why))
    return fail("study",
                nameOptions(why, {{kRenderedScenes, "--scenes"},
                                  {kRenderedFirstScene, "--first-scene"},
                                  {kRenderedSteps, "--steps"},
                                  {kRenderedThreads, "--threads"},
                                  {kRenderedSceneList, "--scene"},
                                  {kRenderedTargets, "--targets"},
                                  {kRenderedTagSize, "--tag-size"}}),
                2);
  return 0;
}

/// The table of the curves on stderr: mean error at the frame and distance checkpoints, NEES.
void printCurves(const std::vector<RenderedCurveSummary>& curves, int steps) {
  const std::vector<int> fc = renderedFrameCheckpoints(steps);
  std::fprintf(stderr, "%-9s %-8s", "method", "fusion");
  for (int f : fc) std::fprintf(stderr, " %9s", ("@" + std::to_string(f) + "f").c_str());
  for (double d : renderedDistanceCheckpoints()) {
    char label[32];
    std::snprintf(label, sizeof label, "@%gcm", 100 * d);
    std::fprintf(stderr, " %9s", label);
  }
  std::fprintf(stderr, " %8s %8s %7s   (mean error [mm]; NEES, inside 95%% at the end)\n",
               "dist[cm]", "NEES", "inside");
  for (const RenderedCurveSummary& c : curves) {
    std::fprintf(stderr, "%-9s %-8s", toString(c.method), toString(c.fusion));
    auto cell = [](double v) {  // "-": no run got there
      if (std::isfinite(v))
        std::fprintf(stderr, " %9.4f", 1e3 * v);
      else
        std::fprintf(stderr, " %9s", "-");
    };
    for (const ErrorStats& s : c.at_frames) cell(s.mean);
    for (const ErrorStats& s : c.at_distance) cell(s.mean);
    const ErrorStats& end = c.at_frames.back();
    std::fprintf(stderr, " %8.2f %8.2f %6.1f%%\n", 100 * c.mean_distance_m, end.mean_nees,
                 100 * end.frac_inside);
  }
  if (curves.empty() || curves.front().bundle_at_frames.empty()) return;
  // study --bundle: the bundle-corrected figures at the frame checkpoints.
  std::fprintf(stderr, "%-9s %-8s", "method", "fusion");
  for (int f : fc) std::fprintf(stderr, " %21s", ("bundle @" + std::to_string(f) + "f").c_str());
  std::fprintf(stderr, "   (mean error [mm], NEES, inside 95%%)\n");
  for (const RenderedCurveSummary& c : curves) {
    std::fprintf(stderr, "%-9s %-8s", toString(c.method), toString(c.fusion));
    for (const ErrorStats& s : c.bundle_at_frames)
      std::fprintf(stderr, " %7.4f %6.2f %5.1f%%", 1e3 * s.mean, s.mean_nees, 100 * s.frac_inside);
    std::fprintf(stderr, "\n");
  }
}

int runStudy(StudyArgs a) {
  std::string why;
  const std::string out = a.session.out.empty() ? newOutputDir("study") : a.session.out;
  if (!a.merge.empty()) return mergeSlices(a, out);
  const fs::path scratch = fs::temp_directory_path() / ("nbv-study-" + std::to_string(::getpid()));
  if (const int c = configureStudy(&a, scratch.string())) return c;
  OutputFolder folder;
  if (const int c = folder.open("--out", out, a.session.force, kRenderedStudyOutputs, &why))
    return fail("study", why, c);
  // Several loops side by side: llvmpipe rasterizes on the calling thread (LP_NUM_THREADS=0)
  // unless the user set it. Debian 12's llvmpipe (Mesa 22.3) crashed, rarely, with its rasterizer
  // threads serving loops side by side (segfaults at one address of libOSMesa, twice in six full
  // studies); without them the study's files are byte-identical and a 2-scene study ran 13%
  // faster on 2 cores, which the loops already fill.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  if ((a.study.threads > 1 || (a.study.threads == 0 && cores > 1)) &&
      !std::getenv("LP_NUM_THREADS"))
    ::setenv("LP_NUM_THREADS", "0", 0);
  InterruptGuard interrupt;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  ProgressLine progress(a.session.quiet);
  std::vector<RenderedScene> scenes;
  if (!a.session.quiet)
    std::cerr << "nbv study: scenes " << a.study.first_scene << ".."
              << a.study.first_scene + a.study.scenes - 1 << ", " << a.methods << " x " << a.fusions
              << ", " << a.study.steps << " frames -> " << out << "\n";
  const bool ok = runRenderedStudy(
      a.study,
      [&](const RenderedProgress& p) {
        const double s = elapsed(), done = static_cast<double>(p.frames_done),
                     total = static_cast<double>(p.frames);
        char line[200];
        std::snprintf(line, sizeof line,
                      "nbv study: %d/%d runs, %ld/%ld frames, %.1f frames/s, %.0f s elapsed, "
                      "%.0f s left",
                      p.runs_done, p.runs, p.frames_done, p.frames, done / s, s,
                      s / std::max(1.0, done) * (total - done));
        progress.update(line);
      },
      &interrupt.flag(), &scenes, &why);
  progress.finish();
  std::error_code ec;
  fs::remove_all(scratch, ec);
  if (!ok) return fail("study", why);
  const double wall = elapsed();
  const bool stopped = static_cast<int>(scenes.size()) < a.study.scenes;
  if (stopped) {
    std::fprintf(stderr, "nbv study: interrupted after %zu of %d scenes; writing them\n",
                 scenes.size(), a.study.scenes);
    if (scenes.empty()) {
      std::fprintf(stderr, "nbv study: no scene finished, nothing written\n");
      return kExitInterrupted;
    }
    a.study.scenes = static_cast<int>(scenes.size());
  }
  nlohmann::json params = a.study.parameters();
  params["first_scene"] = a.study.first_scene;
  params["scenes"] = a.study.scenes;
  if (!writeRenderedStudy(folder.path(), params, scenes, wall, &why, stopped) ||
      !folder.commit(&why))
    return fail("study", why);
  printCurves(summarizeRenderedStudy(params, scenes), a.study.steps);
  std::fprintf(stderr, "nbv study: %d scenes in %.1f s, results in %s\n", a.study.scenes, wall,
               out.c_str());
  if (stopped)
    std::fprintf(stderr,
                 "nbv study: to complete the study run --first-scene %d with the remaining "
                 "scenes and --merge the two folders\n",
                 a.study.first_scene + a.study.scenes);
  std::cout << out << "\n";
  return stopped ? kExitInterrupted : 0;
}

}  // namespace

void addStudyCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<StudyArgs>();
  auto* sub = app.add_subcommand(
      "study",
      "The rendered study: random layouts, every method and fusion, through render + detect");
  RenderedStudyOptions& s = args->study;
  SessionArgs& se = args->session;
  auto* scenes = sub->add_option("--scenes", s.scenes, "Scenes (random layouts)")
                     ->capture_default_str()
                     ->check(inIntRange(1, kMaxCount));
  auto* first = sub->add_option("--first-scene", s.first_scene,
                                "Seed of the first scene (scene i is nbv scene --random --seed "
                                "i): run a slice of a larger study")
                    ->capture_default_str()
                    ->check(inIntRange(0, kMaxFirstIndex));
  sub->add_option("--scene", args->scene_files,
                  "Scene files instead of random layouts (scene i is the i-th file, from 0; "
                  "--first-scene and --scenes then slice the list)")
      ->expected(1, -1);
  sub->add_option("--targets", s.layout.n_targets, "Tags per scene")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxSceneTargets));
  sub->add_option("--tag-size", s.layout.tag_size_m, "Printed tag size incl. white border [m]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxBoardLengthM, true));
  sub->add_option("--steps", s.steps, "Frames per run")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxCount));
  sub->add_option("--methods", args->methods,
                  "Comma-separated: supremum, centroid, circle, straight, oracle")
      ->capture_default_str();
  sub->add_option("--fusions", args->fusions,
                  "Comma-separated fusions, each driving its own trajectories: kalman, cells, "
                  "subpixel (subpixel reads the continuous columns: --pixels subpixel)")
      ->capture_default_str();
  sub->add_option("--pixels", se.pixels,
                  "Pixels of the kalman and cells runs: integer or subpixel (the subpixel fusion "
                  "then runs beside them)")
      ->capture_default_str();
  sub->add_option("--noise", se.noise,
                  "Detector noise file of the subpixel fusion (default: the built-in constants)");
  sub->add_option("--cell-margin-px", se.cell_margin_px,
                  "Cells: widen each detected pixel column by this much on both sides [px]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx));
  sub->add_option("--step-mm", se.step_mm, "Most travel between observations [mm]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxStepMm, true));
  sub->add_option("--sigma-px", se.sigma_px, "Pixel noise sigma of Q [px]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx, true));
  se.rho_option = sub->add_option("--rho", se.rho,
                                  "Field-of-view barrier weight (eq. 13) for every fusion "
                                  "(default: per fusion, as nbv run)")
                      ->check(inRange(0.0, kMaxRho));
  se.modes.add(sub);
  sub->add_option("--decimate", se.decimate, "AprilTag quad decimation (1: full resolution)")
      ->capture_default_str()
      ->check(inRange(1.0, kMaxDecimate));
  sub->add_flag("--full-frame", se.full_frame, "Detect on the whole image every frame");
  sub->add_flag("--no-fit-edges", se.no_fit_edges, kNoFitEdgesHelp);
  sub->add_option("--threads", s.threads,
                  "Closed loops run side by side (0: all cores); each renders its eyes in turn, "
                  "one loop alone renders them in parallel")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxWorkerThreads));
  addWorldOption(sub, &args->world);
  sub->add_flag("--bundle", s.bundle.enabled,
                "Each run also runs the bundle adjustment (lib/doc/bundle.md) on its frames so far "
                "at the frame checkpoints: bundle.csv, bundle_per_scene.csv and summary.json's "
                "\"bundle\" (needs a build with Ceres)");
  sub->add_option("--bundle-corner-px", s.bundle.corner_px,
                  "--bundle: the detector's corner noise, px (each coordinate)")
      ->capture_default_str()
      ->check(inRange(1e-4, 100.0));
  sub->add_option("--bundle-keyframe-px", s.bundle.keyframe_px,
                  "--bundle: how far (a tag's corner motion) a view must be from every keyframe's "
                  "to be a new keyframe, px")
      ->capture_default_str()
      ->check(inRange(0.0, 1000.0));
  sub->add_option("--out", se.out, "Output folder (default: a new folder under out/)")
      ->check(kNonEmptyPath);
  sub->add_flag("--force", se.force,
                "Write into an existing non-empty --out, removing nbv's earlier outputs there");
  sub->add_flag("--quiet", se.quiet, "No progress line");
  sub->add_option("--merge", args->merge,
                  "Merge the outputs of slices (folders written by --out) instead of running")
      ->expected(1, -1);
  sub->callback([args, exit_code, first, scenes] {
    args->first_scene_given = first->count() > 0;
    args->scenes_given = scenes->count() > 0;
    *exit_code = runStudy(*args);
  });
}

}  // namespace nbv::app
