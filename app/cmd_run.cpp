// nbv run: the closed loop on a rendered scene, the product's main job.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bundle_args.hpp"
#include "commands.hpp"
#include "nbv/io/bag_export.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/rosbag_sequence.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/io/shared_errors_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv/scene/scene_layout.hpp"
#include "nbv/study/point_study_report.hpp"
#include "stream_input.hpp"
#include "world_args.hpp"

namespace nbv::app {
namespace {

/// The scene's tags without an estimate in the run's summary.json ("tag 1 was", "tags 1 and 4
/// were"), or "the others were" when the summary cannot be read.
std::string neverLocalized(const Scene& scene, const std::string& summary_path) {
  nlohmann::json summary;
  std::string why;
  if (!readStudyJson(summary_path, 64u << 20, "a run's summary", &summary, &why) ||
      !summary.contains("targets") || !summary["targets"].is_object())
    return "the others were";
  std::vector<int> missing;
  for (const SceneTag& t : scene.tags)
    if (!summary["targets"].contains(std::to_string(t.id))) missing.push_back(t.id);
  if (missing.empty()) return "the others were";
  std::string list;
  for (std::size_t i = 0; i < missing.size(); ++i)
    list += (i == 0 ? "" : i + 1 == missing.size() ? " and " : ", ") + std::to_string(missing[i]);
  return (missing.size() == 1 ? "tag " + list + " was" : "tags " + list + " were");
}
namespace fs = std::filesystem;

struct RunArgs {
  std::string scene;
  std::string rig;
  int steps = 1500;
  std::string record;
  bool render_whole = false;
  std::string world = "ideal";
  SessionArgs session;
  BundleArgs bundle;
};

int runRun(const RunArgs& a) {
  std::string why;
  const std::string scene_path =
      a.scene.empty() ? (std::filesystem::path(dataDir()) / "scenes" / "default.yaml").string()
                      : a.scene;
  auto scene = loadScene(scene_path, &why);
  if (!scene && a.scene.empty())
    why += " (the default scene: give --scene, or set NBV_DATA to nbv's data folder)";
  if (!scene) return fail("run", why);
  std::optional<CalibrationUncertainty> rig_sd;
  if (!a.rig.empty()) {
    const auto rf = loadRigFileOrStream(a.rig, &why);
    if (!rf) return fail("run", why);
    scene->rig = rf->rig;
    rig_sd = rf->calibration_sd;
  }
  RunOptions opt;
  opt.scene = *scene;
  opt.steps = a.steps;
  // --record RUN.bag: the pairs go to a folder beside it first, then into the bag (nbv bag's
  // layout), and the folder is removed.
  const bool record_bag = fs::path(a.record).extension() == ".bag";
  if (record_bag && !rosbagSupported())
    return fail("run",
                std::string("--record ") + a.record +
                    ": this nbv was built without ROS 1 bag support: install Debian's " +
                    kRosbagPackages + " and build nbv again",
                2);
  const std::string record_dir = record_bag ? a.record + ".frames" : a.record;
  std::error_code bag_ec;
  if (record_bag && fs::exists(a.record, bag_ec) && !a.session.force)
    return fail("run", "--record " + a.record + ": the file exists (--force replaces it)", 2);
  opt.record_dir = record_dir;
  opt.window_render = !a.render_whole;
  if (const int c = resolveWorldOption("run", a.world, &opt.world)) return c;
  if (const int c = a.bundle.check("run")) return c;
  SessionOptions& s = opt.session;
  if (!a.session.apply("run", &s, &why)) return fail("run", why, a.session.file_error ? 1 : 2);
  // The scene's family and border unless given: the renderer draws them, the detector decodes.
  if (!a.session.tags.resolve(&scene->family, &scene->border_bits, &why))
    return fail("run", scene_path + ": " + why, 2);
  opt.scene = *scene;
  if (!opt.world.isIdeal() && !a.session.quiet)
    std::cerr << "nbv run: world " << opt.world.name << " (seed " << opt.world.seed << ")\n";
  // The shared errors the fusions consider (lib/doc/fusions.md, "Where the uncertainty comes
  // from"): the world's deviations, the calibration's replaced by the rig file's when it states
  // them; the ideal world renders the believed rig exactly, so it considers none.
  if (rig_sd && !opt.world.isIdeal()) {
    s.shared = sharedErrorsOf(opt.world);
    s.shared.calibration = *rig_sd;
    s.shared_source = a.rig + " (calibration_sd) and world " + opt.world.name + " (odometry)";
  } else if (rig_sd && !rig_sd->isZero() && !a.session.quiet) {
    std::cerr << "nbv run: " << a.rig
              << ": calibration_sd not considered: the ideal world renders the rig exactly\n";
  }
  s.detector.family = scene->family;
  s.detector.border_bits = scene->border_bits;
  if (!checkSteps(a.steps, &why)) return fail("run", "--steps: " + why, 2);
  s.rig = scene->rig;
  if (!s.isValid(&why)) return fail("run", why, 2);
  // The size layer before any renderer or detector exists (--rig or the scene's rig, --decimate).
  if (!checkFrameSize(s.rig, s.detector, &why))
    return fail("run", (a.rig.empty() ? scene_path : a.rig) + ": " + why, 2);
  if (!checkStepInScene(*scene, s.planner.step_m, &why))
    return fail("run", nameOptions(why, {{kPlannerStep, "--step-mm"}}) + " in " + scene_path, 2);
  if (!a.record.empty() && outputHoldsInput("--out", s.out_dir, {record_dir}, &why))
    return fail("run", why, 2);
  // Both folders written into temporary siblings and moved into place at the end.
  const std::string out = s.out_dir;
  OutputFolder folder, record;
  if (const int c = folder.open("--out", out, a.session.force, kSessionOutputs, &why))
    return fail("run", why, c);
  s.out_dir = folder.path();
  if (!a.record.empty()) {
    if (const int c = record.open("--record", record_dir, a.session.force, kRecordOutputs, &why))
      return fail("run", why, c);
    opt.record_dir = record.path();
  }
  bool any_visible = false;
  for (const SceneTag& t : scene->tags)
    any_visible = any_visible || inCommonView(s.rig, scene->start.toCamera(t.position));
  if (!any_visible)
    std::cerr << "nbv run: warning: " << scene_path
              << ": no tag is in both cameras' field of view from the start pose\n";
  else if (std::string layout; !checkLayout(*scene, scene->start, &layout))
    std::cerr << "nbv run: warning: " << scene_path << ": from the start pose, " << layout
              << "\n";  // the layout warning of nbv scene
  if (!a.session.quiet)
    std::cerr << "nbv run: " << scene_path << ", " << a.session.method << ", " << a.steps
              << " frames -> " << out << "\n";
  VideoOutput video;
  if (const int c = video.attach(a.session, &s, &why)) return fail("run", why, c);
  std::shared_ptr<BundleRun> bundle;
  if (a.bundle.enabled) {
    // The corners of every associated tag, the odometry and, in a world, the true pose.
    bundle = std::make_shared<BundleRun>("run", a.bundle, a.session.quiet);
    bundle->setRig(s.rig);
    // The prior of the rig correction: what the fusions consider, else the stated default.
    if (const SharedErrors considered = loopSharedErrors(opt); considered.active())
      bundle->setCalibrationUncertainty(considered.calibration);
    bundle->setScene(*scene);
    std::map<int, Vec2> truth;
    for (const SceneTag& t : scene->tags) truth[t.id] = t.position;
    bundle->setTruth(truth);
    opt.on_report = [bundle](int frame, const Pose2& pose, const Pose2* true_pose,
                             const FrameReport& rep) {
      bundle->add(frame, &pose, true_pose ? true_pose : &pose, rep);
    };
    opt.before_summary = [bundle, dir = s.out_dir](nlohmann::json* extra, std::string* w) {
      return bundle->finish(dir, extra, w);
    };
  }
  InterruptGuard interrupt;
  RunStats stats;
  ProgressLine progress(a.session.quiet);
  const bool ok = runClosedLoop(
      opt,
      [&progress](const RunProgress& p) {
        char line[256];
        std::snprintf(line, sizeof line,
                      "nbv run: frame %d/%d  distance %.4f m  mean trace %.3e m^2  "
                      "mean error %.2f mm  %.1f fps",
                      p.frame + 1, p.frames, p.distance_m, p.mean_trace, 1e3 * p.mean_error_m,
                      p.fps);
        progress.update(line);
      },
      &interrupt.flag(), &stats, &why);
  progress.finish();
  if (!ok)
    return fail("run", record.named(folder.named(why)) + " (nothing written to " + out +
                           (a.record.empty() ? "" : " or " + a.record) + ")");
  if (!video.finish(&why)) return fail("run", why);
  if (!folder.commit(&why) || (!a.record.empty() && !record.commit(&why))) return fail("run", why);
  if (!video.describe().empty()) std::cerr << "nbv run: video " << video.describe() << "\n";
  if (record_bag) {
    auto rec = SequenceReader::open(record_dir, "", &why);
    int frames = 0, skipped = 0;
    if (!rec || !writeSequenceBag(*rec, a.record, &frames, &skipped, &why))
      return fail("run", "--record " + why + " (the pairs are in " + record_dir + ")");
    // The shared errors the run considered (a non-ideal world), where the CameraInfo has no
    // place for them: RUN.calibration_sd.yaml and RUN.odometry.yaml (replay_shared.hpp); a
    // previous recording's (--force) removed, so that an ideal run's bag declares itself exact.
    for (const char* suffix : {kBagCalibrationSdSuffix, ".odometry.yaml"})
      fs::remove(bagCompanion(a.record, suffix), bag_ec);
    if (rec->rig().calibration_sd &&
        !saveCalibrationSd(bagCompanion(a.record, kBagCalibrationSdSuffix),
                           *rec->rig().calibration_sd, &why))
      return fail("run", "--record " + why);
    rec.reset();
    // The truth and the noise model beside the bag (RUN.targets.csv, RUN.noise.yaml).
    for (const auto& [name, suffix] :
         {std::pair<std::string, std::string>{"targets.csv", ".targets.csv"},
          {"noise.yaml", ".noise.yaml"},
          {"odometry.yaml", ".odometry.yaml"}})
      if (fs::exists(fs::path(record_dir) / name, bag_ec))
        fs::copy_file(fs::path(record_dir) / name, bagCompanion(a.record, suffix),
                      fs::copy_options::overwrite_existing, bag_ec);
    fs::remove_all(record_dir, bag_ec);
    std::cerr << "nbv run: recorded " << frames << " pairs -> " << a.record << "\n";
  }
  std::fprintf(stderr, "nbv run: %d frames in %.2f s (%.1f fps; render+detect %.2f s wall)%s\n",
               stats.frames, stats.wall_s, stats.fps(), stats.sense_wall_s,
               stats.stopped ? ", interrupted" : "");
  std::cout << out << "\n";
  if (stats.stopped) return kExitInterrupted;
  if (stats.targets_localized > 0 && stats.targets_localized < static_cast<int>(scene->tags.size()))
    std::cerr << "nbv run: warning: " << stats.targets_localized << " of the scene's "
              << scene->tags.size() << " tags localized; "
              << neverLocalized(*scene, (fs::path(out) / "summary.json").string())
              << " never seen in both images\n";
  if (warnNothingLocalized("run", scene_path, stats.frames, stats.frames_with_detections,
                           stats.targets_localized, stats.rejections, s.detector))
    return kExitNoDetection;
  return 0;
}

}  // namespace

void addRunCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<RunArgs>();
  auto* sub = app.add_subcommand(
      "run", "Closed loop on a rendered scene: render, detect, fuse, plan, move (the main job)");
  sub->add_option("--scene", a->scene, "Scene file (default: data/scenes/default.yaml)");
  sub->add_option("--rig", a->rig,
                  "Rig overriding the scene's: a file, a pair A,B or a folder (see nbv rig)");
  sub->add_option("--steps", a->steps, "Observations (frames)")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxCount));
  sub->add_option("--record", a->record,
                  "Save the raw pairs as a replayable sequence folder, or as a ROS 1 bag when the "
                  "name ends in .bag (images, CameraInfo and the poses on /nbv/rig_pose)")
      ->check(kNonEmptyPath);
  a->session.tag_defaults = " (default: the scene's family and border_bits)";
  sub->add_flag("--render-whole", a->render_whole,
                "Render every image whole (default: only the windows the tag tracker reads when "
                "it has them; the observations are the same)");
  addWorldOption(sub, &a->world);
  a->bundle.add(sub, false);
  a->session.add(sub);
  sub->callback([a, exit_code] { *exit_code = runRun(*a); });
}

}  // namespace nbv::app
