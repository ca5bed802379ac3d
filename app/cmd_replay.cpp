// nbv replay: the estimator on a recorded stereo sequence, with the controller's advice.
#include <atomic>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "pipeline/replay.hpp"

namespace nbv::app {
namespace {

struct ReplayArgs {
  std::string sequence;
  std::string rig;
  std::string objective = "supremum";
  std::string out;
  int dump_every = 0;
  int threads = 1;
  double decimate = 1.0;
  bool full_frame = false;
  double sigma_px = 0.25;
  double step_mm = 0.1;
};

int runReplay(const ReplayArgs& a) {
  std::string why;
  const auto method = parseMethod(a.objective);
  if (!method)
    return fail("replay",
                "--objective: unknown '" + a.objective +
                    "' (known: supremum, centroid, circle, straight, oracle)",
                2);
  ReplayOptions opt;
  opt.sequence_dir = a.sequence;
  opt.rig_path = a.rig;
  SessionOptions& s = opt.session;
  s.method = *method;
  s.noise = PixelNoise{a.sigma_px, a.sigma_px};
  s.planner.step_m = a.step_mm * 1e-3;
  s.planner.baseline_step_m = s.planner.step_m;
  s.detector.threads = a.threads;
  s.detector.decimate = a.decimate;
  s.tracker.enabled = !a.full_frame;
  s.dump_every = a.dump_every;
  s.out_dir = a.out.empty() ? newOutputDir("replay") : a.out;
  if (!ensureWritableDir(s.out_dir, &why)) return fail("replay", why);
  std::cerr << "nbv replay: " << a.sequence << " -> " << s.out_dir << "\n";
  InterruptGuard interrupt;
  ReplayStats stats;
  const bool ok = replaySequence(
      opt,
      [](const ReplayProgress& p) {
        if (!p.skipped.empty()) {
          std::fprintf(stderr, "\nnbv replay: warning: skipped a frame: %s\n", p.skipped.c_str());
          return;
        }
        std::fprintf(stderr, "\rnbv replay: frame %zu/%zu  mean trace %.3e m^2  %.1f fps   ",
                     p.frame, p.frames, p.mean_trace, p.fps);
      },
      &interrupt.flag(), &stats, &why);
  std::fprintf(stderr, "\n");
  if (!ok) return fail("replay", why);
  std::fprintf(stderr, "nbv replay: %d frames used, %d skipped, %.2f s%s%s\n", stats.frames,
               stats.skipped, stats.wall_s, stats.rectified ? ", rectified" : "",
               stats.stopped ? ", interrupted" : "");
  std::cout << s.out_dir << "\n";
  if (stats.stopped) return 130;
  return stats.frames == 0 ? fail("replay", a.sequence + ": no usable frame") : 0;
}

}  // namespace

void addReplayCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<ReplayArgs>();
  auto* sub = app.add_subcommand(
      "replay", "Localize the tags of a recorded stereo sequence (DESIGN.md or EuRoC/ASL layout)");
  sub->add_option("SEQ", a->sequence, "Sequence folder")->required();
  sub->add_option("--rig", a->rig, "Rig file (default: SEQ/rig.yaml)");
  sub->add_option("--objective", a->objective,
                  "Objective of the recommendation: supremum, centroid, circle, straight, oracle")
      ->capture_default_str();
  sub->add_option("--out", a->out, "Output folder (default: a new folder under out/)");
  sub->add_option("--dump-frames", a->dump_every,
                  "Write annotated frames every N frames (N = 1 when given without a value)")
      ->expected(0, 1)
      ->default_str("1");
  sub->add_option("--threads", a->threads, "AprilTag worker threads per eye")
      ->capture_default_str();
  sub->add_flag("--full-frame", a->full_frame,
                "Detect on the whole image every frame (default: around the previous frame's tags, "
                "with a whole-image detection every 30 frames)");
  sub->add_option("--decimate", a->decimate, "AprilTag quad decimation")->capture_default_str();
  sub->add_option("--sigma-px", a->sigma_px, "Pixel noise sigma of Q [px]")->capture_default_str();
  sub->add_option("--step-mm", a->step_mm, "Step of the recommendation [mm]")
      ->capture_default_str();
  sub->callback([a, exit_code] { *exit_code = runReplay(*a); });
}

}  // namespace nbv::app
