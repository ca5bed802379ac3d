// nbv replay: the estimator on a recorded stereo sequence, with the controller's advice.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/pipeline/replay.hpp"

namespace nbv::app {
namespace {

struct ReplayArgs {
  std::string sequence;
  std::string rig;
  SessionArgs session;
};

int runReplay(const ReplayArgs& a) {
  std::string why;
  ReplayOptions opt;
  opt.sequence_dir = a.sequence;
  opt.rig_path = a.rig;
  SessionOptions& s = opt.session;
  if (!a.session.apply("replay", &s, &why))
    return fail("replay", why, a.session.file_error ? 1 : 2);
  // Without --noise, the sequence's own model (a recording of nbv run) replaces the built-in one.
  const auto own = std::filesystem::path(a.sequence) / kSequenceNoiseFile;
  std::error_code own_ec;
  if (a.session.noise.empty() && std::filesystem::exists(own, own_ec)) {
    const auto model = loadDetectorNoise(own.string(), &why);
    if (!model) return fail("replay", why);  // a file fault: exit class 1
    s.detector_noise = *model;
    s.detector_noise_source = own.string();
  }
  if (outputHoldsInput("--out", s.out_dir, {a.sequence}, &why)) return fail("replay", why, 2);
  // The input before the output: a missing SEQ is reported as such, not as an output folder that
  // cannot be made (and no empty output folder is left behind).
  std::error_code ec;
  if (!std::filesystem::is_directory(a.sequence, ec))
    return fail("replay", a.sequence + (std::filesystem::exists(a.sequence, ec)
                                            ? ": not a folder"
                                            : ": no such sequence folder"));
  // Written into a temporary sibling and moved into place at the end: a sequence or rig refused
  // while reading, or an error, leaves the previous --out as it was.
  const std::string out = s.out_dir;
  OutputFolder folder;
  if (const int c = folder.open("--out", out, a.session.force, kSessionOutputs, &why))
    return fail("replay", why, c);
  s.out_dir = folder.path();
  if (!a.session.quiet) std::cerr << "nbv replay: " << a.sequence << " -> " << out << "\n";
  VideoOutput video;
  if (const int c = video.attach(a.session, &s, &why)) return fail("replay", why, c);
  InterruptGuard interrupt;
  ReplayStats stats;
  ProgressLine progress(a.session.quiet);
  const bool ok = replaySequence(
      opt,
      [&progress](const ReplayProgress& p) {
        if (!p.warning.empty()) {
          progress.note("nbv replay: warning: " + p.warning);
          return;
        }
        if (!p.skipped.empty()) {
          progress.note("nbv replay: warning: skipped a frame: " + p.skipped);
          return;
        }
        char line[160];
        std::snprintf(line, sizeof line, "nbv replay: frame %zu/%zu  mean trace %.3e m^2  %.1f fps",
                      p.frame, p.frames, p.mean_trace, p.fps);
        progress.update(line);
      },
      &interrupt.flag(), &stats, &why);
  progress.finish();
  if (!ok) return fail("replay", folder.named(nameRigOptions(why)));
  if (!video.finish(&why)) return fail("replay", why);
  if (!folder.commit(&why)) return fail("replay", why);
  if (!video.describe().empty()) std::cerr << "nbv replay: video " << video.describe() << "\n";
  std::fprintf(stderr, "nbv replay: %d frames used, %d skipped, %.2f s%s%s\n", stats.frames,
               stats.skipped, stats.wall_s, stats.rectified ? ", rectified" : "",
               stats.stopped ? ", interrupted" : "");
  std::cout << out << "\n";
  if (!stats.conversion.empty())
    std::fprintf(stderr, "nbv replay: note: %s\n", stats.conversion.c_str());
  if (stats.stopped) return kExitInterrupted;
  if (stats.frames == 0) return fail("replay", a.sequence + ": no usable frame");
  if (warnNothingLocalized("replay", a.sequence, stats.frames, stats.frames_with_detections,
                           stats.targets_localized, stats.rejections, s.detector))
    return kExitNoDetection;
  return 0;
}

}  // namespace

void addReplayCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<ReplayArgs>();
  auto* sub = app.add_subcommand(
      "replay", "Localize the tags of a recorded stereo sequence (nbv's own or EuRoC/ASL layout)");
  sub->add_option("SEQ", a->sequence, "Sequence folder")->required();
  sub->add_option("--rig", a->rig,
                  "Rig: a file, a pair A,B or a folder, any format nbv rig reads (default: "
                  "SEQ/rig.yaml, else SEQ/mav0/cam0+cam1/sensor.yaml)");
  a->session.add(sub);
  sub->callback([a, exit_code] { *exit_code = runReplay(*a); });
}

}  // namespace nbv::app
