// nbv detector-noise: measure the AprilTag detector's error against the projected truth on
// rendered frames of a scene (random and slowly moving poses) or on a recorded sequence with
// poses.csv and targets.csv, and write the fitted noise model (OpenCV FileStorage YAML).
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/scene/scene_layout.hpp"
#include "nbv/study/detector_noise_study.hpp"

namespace nbv::app {
namespace {

struct NoiseArgs {
  std::string scene, sequence, rig, out;
  DetectorNoiseStudyOptions study;
  int threads = 1, random_scenes = 0;
  std::uint64_t first_seed = 1001;
  bool no_fit_edges = false;
  double step_mm = 0.1;
  std::string path_kind = "planned";
  TagArgs tags;
};

void printStats(const char* what, const ResidualStats& st) {
  if (st.left.samples == 0) return;
  std::printf("%s (%zu observations)\n", what, st.left.samples);
  std::printf("  eye    bias_px   sd_px   frame-to-frame corr\n");
  const EyeResidualStats* e[2] = {&st.left, &st.right};
  const char* names[2] = {"left ", "right"};
  for (int i = 0; i < 2; ++i)
    std::printf("  %s  %+8.4f  %7.4f   %s\n", names[i], e[i]->mean_px, e[i]->sd_px,
                std::isfinite(e[i]->lag1_correlation)
                    ? std::to_string(e[i]->lag1_correlation).substr(0, 6).c_str()
                    : "-");
  if (std::isfinite(st.eye_correlation))
    std::printf("  correlation between the eyes (series means removed): %.3f\n",
                st.eye_correlation);
}

int runDetectorNoise(const NoiseArgs& a) {
  std::string why;
  if (!a.scene.empty() + !a.sequence.empty() + (a.random_scenes > 0) > 1)
    return fail("detector-noise",
                "give one of --scene, --sequence and --random-scenes, not several", 2);
  DetectorNoiseStudyOptions opt = a.study;
  opt.detector.threads = a.threads;
  opt.detector.fit_edges = !a.no_fit_edges;
  opt.step_m = 1e-3 * a.step_mm;
  opt.path_kind = a.path_kind == "walk" ? NoisePaths::Walk : NoisePaths::Planned;
  if (!opt.isValid(&why))
    return fail("detector-noise",
                nameOptions(why, {{"frames", "--frames"},
                                  {"paths", "--paths"},
                                  {"random poses", "--random-poses"},
                                  {"step", "--step-mm"},
                                  {"outlier threshold", "--outlier-px"},
                                  {"threads", "--threads"}}),
                2);
  std::string out = a.out;
  if (out.empty())
    out = (std::filesystem::path(newOutputDir("detector-noise")) / "noise.yaml").string();
  const std::string dir = std::filesystem::path(out).parent_path().string();
  if (!dir.empty() && !ensureWritableDir(dir, &why)) return fail("detector-noise", why);
  InterruptGuard interrupt;
  auto progress = [](const NoiseStudyProgress& p) {
    if (p.done % 20 == 0 || p.done == p.total)
      std::fprintf(stderr, "\rnbv detector-noise: frame %d/%d   ", p.done, p.total);
  };
  std::optional<DetectorNoiseReport> rep;
  if (!a.sequence.empty()) {
    if (!a.tags.resolve(&opt.detector.family, &opt.detector.border_bits, &why))
      return fail("detector-noise", why, 2);
    rep = studySequenceNoise(a.sequence, a.rig, opt.detector, opt.outlier_px, progress,
                             &interrupt.flag(), &why);
  } else if (a.random_scenes > 0) {
    // The random layouts of `nbv scene --random --seed S` for S = first_seed, first_seed + 1, ...
    std::vector<Scene> scenes;
    for (int i = 0; i < a.random_scenes; ++i) {
      RandomSceneOptions ro;
      ro.seed = a.first_seed + static_cast<std::uint64_t>(i);
      auto s = randomScene(ro, paperBaseScene(), &why);
      if (!s) return fail("detector-noise", "random scene " + std::to_string(ro.seed) + ": " + why);
      if (!a.tags.resolve(&s->family, &s->border_bits, &why)) return fail("detector-noise", why, 2);
      scenes.push_back(*s);
    }
    opt.detector.family = scenes.front().family;
    opt.detector.border_bits = scenes.front().border_bits;
    rep = studyDetectorNoise(scenes, opt, progress, &interrupt.flag(), &why);
    if (rep)
      rep->source = "random scenes " + std::to_string(a.first_seed) + "-" +
                    std::to_string(a.first_seed + static_cast<std::uint64_t>(a.random_scenes) - 1);
  } else {
    const std::string path =
        a.scene.empty() ? (std::filesystem::path(dataDir()) / "scenes" / "default.yaml").string()
                        : a.scene;
    auto scene = loadScene(path, &why);
    if (!scene) return fail("detector-noise", why);
    // The scene's family and border unless given: rendered and detected alike.
    if (!a.tags.resolve(&scene->family, &scene->border_bits, &why))
      return fail("detector-noise", path + ": " + why, 2);
    opt.detector.family = scene->family;
    opt.detector.border_bits = scene->border_bits;
    rep = studyDetectorNoise(*scene, opt, progress, &interrupt.flag(), &why);
    if (rep) rep->source = path;
  }
  std::fprintf(stderr, "\n");
  if (!rep) return fail("detector-noise", why);
  std::printf(
      "detector noise on %s: %d frames, %d tag observations; left out: %d missed, %d possibly "
      "occluded, %d outliers (> %g px)\n",
      rep->source.c_str(), rep->frames, rep->detections, rep->missed, rep->occluded, rep->outliers,
      opt.outlier_px);
  printStats("random poses", rep->random);
  printStats("slowly moving poses", rep->moving);
  const DetectorNoise& m = rep->model;
  std::printf("model (u = pi(x) + mean + beta + c + w):\n");
  std::printf(
      "  coverage: sds scaled by %.3f (95%% NEES quantile %.2f over %d checkpoints of the "
      "paths; 5.99 is honest)\n",
      rep->coverage.factor, rep->coverage.nees_q95, rep->coverage.samples);
  std::printf("  clock: one step per %.4f px of the tags' image change (half size %.3f m)\n",
              m.step_image_px, m.clock_half_size_m);
  std::printf("  shared drift beta: sd %.4f px, phi_b %.4f per step\n", m.sigma_bias_px,
              m.phi_bias);
  for (Eye e : kEyes)
    std::printf("  %s: mean %+.4f px, AR(1) sd %.4f px phi %.3f, white sd %.4f px\n",
                e == Eye::Left ? "left " : "right", m.eye(e).mean_px, m.eye(e).sigma_ar_px,
                m.eye(e).phi, m.eye(e).sigma_white_px);
  if (!saveDetectorNoise(out, m, &*rep, &why)) return fail("detector-noise", why);
  std::printf("wrote %s\n", out.c_str());
  return interrupt.flag().load() ? kExitInterrupted : 0;
}

}  // namespace

void addDetectorNoiseCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<NoiseArgs>();
  auto* sub = app.add_subcommand(
      "detector-noise",
      "Measure the AprilTag detector's error (bias, sd, frame-to-frame correlation) against the "
      "projected truth and write the noise model file");
  sub->add_option("--scene", a->scene, "Scene to render (default: data/scenes/default.yaml)");
  sub->add_option("--sequence", a->sequence,
                  "Recorded sequence with poses.csv and targets.csv instead of a scene");
  sub->add_option("--rig", a->rig, "Rig file of the sequence (default: SEQ/rig.yaml)");
  sub->add_option("--frames", a->study.frames, "Frames per slowly moving path")
      ->capture_default_str()
      ->check(inIntRange(3, kMaxCount));
  sub->add_option("--paths", a->study.paths, "Slowly moving paths")
      ->capture_default_str()
      ->check(inIntRange(1, 10000));
  sub->add_option("--path-kind", a->path_kind,
                  "How the paths move: planned (as nbv run moves: the next-best-view planner on "
                  "the path's own detections) or walk (a random walk looking at the tags)")
      ->check(CLI::IsMember({"planned", "walk"}))
      ->capture_default_str();
  sub->add_option("--random-poses", a->study.random_poses, "Independent random poses")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxCount));
  sub->add_option("--step-mm", a->step_mm, "Travel per frame along a path, mm (the run's step)")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxStepMm, true));
  sub->add_option("--outlier-px", a->study.outlier_px,
                  "Residuals beyond this are outliers, left out and counted")
      ->capture_default_str()
      ->check(inRange(0.0, 100.0, true));
  sub->add_option("--seed", a->study.seed, "Seed of the poses")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxSeed));
  sub->add_option("--threads", a->threads, "AprilTag threads")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxDetectorThreads));
  sub->add_option("--random-scenes", a->random_scenes,
                  "Measure on this many random layouts (nbv scene --random, seeds from "
                  "--first-seed), pooled into one model, instead of one scene")
      ->check(inIntRange(1, 1000));
  sub->add_option("--first-seed", a->first_seed, "Seed of the first --random-scenes layout")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxSeed - 1000));
  sub->add_flag("--no-fit-edges", a->no_fit_edges, kNoFitEdgesHelp);
  a->tags.add(sub, " (default: the scene's; tag36h11 and 1 for a --sequence)");
  sub->add_option("--out", a->out,
                  "Noise file to write (default: out/detector-noise-<time>/noise.yaml)")
      ->check(kNonEmptyPath);
  sub->callback([a, exit_code] { *exit_code = runDetectorNoise(*a); });
}

}  // namespace nbv::app
