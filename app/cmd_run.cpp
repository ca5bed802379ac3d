// nbv run: the closed loop on a rendered scene, the product's main job.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "io/rig_file.hpp"
#include "io/scene.hpp"
#include "pipeline/closed_loop.hpp"

namespace nbv::app {
namespace {

struct RunArgs {
  std::string scene;
  std::string rig;
  std::string objective = "supremum";
  int steps = 1500;
  double step_mm = 0.1;
  double sigma_px = 0.25;
  std::string out;
  int dump_every = 0;
  std::string record;
  int threads = 1;
  double decimate = 1.0;
  bool full_frame = false;
  double rho = 1e-5;
};

int runRun(const RunArgs& a) {
  std::string why;
  const std::string scene_path =
      a.scene.empty() ? (std::filesystem::path(dataDir()) / "scenes" / "default.yaml").string()
                      : a.scene;
  auto scene = loadScene(scene_path, &why);
  if (!scene) return fail("run", why);
  if (!a.rig.empty()) {
    const auto rf = loadRigFile(a.rig, &why);
    if (!rf) return fail("run", why);
    scene->rig = rf->rig;
  }
  const auto method = parseMethod(a.objective);
  if (!method)
    return fail("run",
                "--objective: unknown '" + a.objective +
                    "' (known: supremum, centroid, circle, straight, oracle)",
                2);
  RunOptions opt;
  opt.scene = *scene;
  opt.steps = a.steps;
  opt.record_dir = a.record;
  SessionOptions& s = opt.session;
  s.method = *method;
  s.noise = PixelNoise{a.sigma_px, a.sigma_px};
  s.planner.step_m = a.step_mm * 1e-3;
  s.planner.baseline_step_m = s.planner.step_m;
  s.planner.flow.rho = a.rho;
  s.detector.threads = a.threads;
  s.detector.decimate = a.decimate;
  s.tracker.enabled = !a.full_frame;
  s.dump_every = a.dump_every;
  s.out_dir = a.out.empty() ? newOutputDir("run") : a.out;
  if (a.steps < 1) return fail("run", "--steps must be >= 1, got " + std::to_string(a.steps), 2);
  s.rig = scene->rig;
  if (!s.isValid(&why)) return fail("run", why, 2);
  if (!ensureWritableDir(s.out_dir, &why)) return fail("run", why);
  std::cerr << "nbv run: " << scene_path << ", " << a.objective << ", " << a.steps << " frames -> "
            << s.out_dir << "\n";
  InterruptGuard interrupt;
  RunStats stats;
  const bool ok = runClosedLoop(
      opt,
      [](const RunProgress& p) {
        std::fprintf(stderr,
                     "\rnbv run: frame %d/%d  distance %.4f m  mean trace %.3e m^2  "
                     "mean error %.2f mm  %.1f fps   ",
                     p.frame + 1, p.frames, p.distance_m, p.mean_trace, 1e3 * p.mean_error_m,
                     p.fps);
      },
      &interrupt.flag(), &stats, &why);
  std::fprintf(stderr, "\n");
  if (!ok) return fail("run", why + " (outputs so far are in " + s.out_dir + ")");
  std::fprintf(stderr, "nbv run: %d frames in %.2f s (%.1f fps; render+detect %.2f s wall)%s\n",
               stats.frames, stats.wall_s, stats.fps(), stats.sense_wall_s,
               stats.stopped ? ", interrupted" : "");
  std::cout << s.out_dir << "\n";
  return stats.stopped ? 130 : 0;
}

}  // namespace

void addRunCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand(
      "run", "Closed loop on a rendered scene: render, detect, fuse, plan, move (the main job)");
  sub->add_option("--scene", a->scene, "Scene file (default: data/scenes/default.yaml)");
  sub->add_option("--rig", a->rig, "Rig file overriding the scene's rig");
  sub->add_option("--objective", a->objective, "supremum, centroid, circle, straight or oracle")
      ->capture_default_str();
  sub->add_option("--steps", a->steps, "Observations (frames)")->capture_default_str();
  sub->add_option("--step-mm", a->step_mm, "Most travel between observations [mm]")
      ->capture_default_str();
  sub->add_option("--sigma-px", a->sigma_px, "Pixel noise sigma of Q [px]")->capture_default_str();
  sub->add_option("--rho", a->rho, "Field-of-view barrier weight (eq. 13)")->capture_default_str();
  sub->add_option("--out", a->out, "Output folder (default: a new folder under out/)");
  sub->add_option("--dump-frames", a->dump_every,
                  "Write annotated frames every N frames (N = 1 when given without a value)")
      ->expected(0, 1)
      ->default_str("1");
  sub->add_option("--record", a->record, "Save the raw pairs as a replayable sequence folder");
  sub->add_option("--threads", a->threads, "AprilTag worker threads per eye")
      ->capture_default_str();
  sub->add_flag("--full-frame", a->full_frame,
                "Detect on the whole image every frame (default: around the previous frame's tags, "
                "with a whole-image detection every 30 frames)");
  sub->add_option("--decimate", a->decimate, "AprilTag quad decimation (1: full resolution)")
      ->capture_default_str();
  sub->callback([a, exit_code] { *exit_code = runRun(*a); });
}

}  // namespace nbv::app
