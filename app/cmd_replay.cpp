// nbv replay: the estimator on a recorded stereo sequence, with the controller's advice.
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "bundle_args.hpp"
#include "commands.hpp"
#include "nbv/io/bag_export.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/rosbag_sequence.hpp"
#include "nbv/io/shared_errors_file.hpp"
#include "nbv/pipeline/replay.hpp"

namespace nbv::app {
namespace {

struct ReplayArgs {
  std::string sequence;
  std::string rig;
  std::string left_topic, right_topic, tags_bag, poses_topic, poses_frame;
  double pair_tolerance_ms = 1.0;
  std::string calibration_sd, odometry_sd;
  SessionArgs session;
  BundleArgs bundle;
};

/// --calibration-sd and --odometry-sd into `shared`: 0, or the exit code of a refused value
/// (2: a malformed value; 1: a file that cannot be read or holds no valid map).
int parseSharedOptions(const ReplayArgs& a, ReplayShared* shared) {
  std::string why;
  bool file_error = false;
  if (!a.calibration_sd.empty()) {
    CalibrationUncertainty c;
    if (!parseCalibrationSdText(a.calibration_sd, &c, &why, &file_error))
      return fail("replay", "--calibration-sd " + a.calibration_sd + ": " + why,
                  file_error ? 1 : 2);
    shared->calibration = c;
    shared->calibration_text = a.calibration_sd;
  }
  if (!a.odometry_sd.empty()) {
    OdometryUncertainty o;
    if (!parseOdometrySdText(a.odometry_sd, &o, &why, &file_error))
      return fail("replay", "--odometry-sd " + a.odometry_sd + ": " + why, file_error ? 1 : 2);
    shared->odometry = o;
    shared->odometry_text = a.odometry_sd;
  }
  return 0;
}

int runReplay(const ReplayArgs& a) {
  std::string why;
  ReplayOptions opt;
  opt.sequence_dir = a.sequence;
  opt.rig_path = a.rig;
  opt.bag.left_topic = a.left_topic;
  opt.bag.right_topic = a.right_topic;
  opt.bag.pair_tolerance_s = a.pair_tolerance_ms * 1e-3;
  opt.bag.poses_topic = a.poses_topic;
  opt.bag.poses_frame = a.poses_frame;
  // The shared errors to consider instead of the sequence's (replay_shared.hpp).
  if (const int c = parseSharedOptions(a, &opt.shared)) return c;
  SessionOptions& s = opt.session;
  if (!a.session.apply("replay", &s, &why))
    return fail("replay", why, a.session.file_error ? 1 : 2);
  if (const int c = a.bundle.check("replay")) return c;
  if (a.bundle.tag_size_m > 0 && !a.bundle.enabled)
    return fail("replay", "--tag-size-m is the bundle adjustment's: give --bundle too", 2);
  // Without --noise, the sequence's own model (a recording of nbv run) replaces the built-in one.
  // (a bag's: RUN.noise.yaml beside it)
  const auto own = looksLikeRosBag(a.sequence)
                       ? std::filesystem::path(bagCompanion(a.sequence, ".noise.yaml"))
                       : std::filesystem::path(a.sequence) / kSequenceNoiseFile;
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
  const bool bag = looksLikeRosBag(a.sequence);
  if (bag && !rosbagSupported())
    return fail("replay", a.sequence +
                              ": a ROS 1 bag, but this nbv was built without bag support: "
                              "install Debian's " +
                              kRosbagPackages + " and build nbv again");
  if (!a.tags_bag.empty() && !rosbagSupported())
    return fail("replay",
                std::string("--tags-bag: this nbv was built without ROS 1 bag support: "
                            "install Debian's ") +
                    kRosbagPackages + " and build nbv again",
                2);
  if (!bag && (!a.left_topic.empty() || !a.right_topic.empty()))
    return fail(
        "replay",
        "--left and --right name the image topics of a ROS 1 bag; " + a.sequence + " is not one",
        2);
  if (!bag && !std::filesystem::is_directory(a.sequence, ec))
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
  std::shared_ptr<BundleRun> bundle;
  if (a.bundle.enabled) {
    // The corners of every associated tag and the sequence's poses when it has them.
    bundle = std::make_shared<BundleRun>("replay", a.bundle, a.session.quiet);
    bundle->setFamily(s.detector.family, s.detector.border_bits);
    opt.on_report = [bundle](int frame, const Pose2& pose, bool has_pose, const FrameReport& rep) {
      bundle->add(frame, has_pose ? &pose : nullptr, nullptr, rep);
    };
    opt.before_summary = [bundle, dir = s.out_dir](const SessionOptions& so, nlohmann::json* extra,
                                                   std::string* w) {
      bundle->setRig(so.rig);
      bundle->setTruth(so.truth);
      // The rig correction's prior: the calibration uncertainty the fusions considered.
      if (!so.shared.calibration.isZero()) bundle->setCalibrationUncertainty(so.shared.calibration);
      return bundle->finish(dir, extra, w);
    };
  }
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
  if (!ok)
    return fail("replay", folder.named(nameOptions(nameRigOptions(why),
                                                   {{"give the left and right image topics",
                                                     "--left TOPIC --right TOPIC"},
                                                    {"give a rig file", "--rig"}})));
  if (!video.finish(&why)) return fail("replay", why);
  if (!a.tags_bag.empty()) {
    int poses = 0;
    if (!writeTagsBag(s.out_dir + "/observations.csv", a.tags_bag, &poses, &why))
      return fail("replay", "--tags-bag " + why);
    std::fprintf(stderr, "nbv replay: %d tag positions with covariance -> %s\n", poses,
                 a.tags_bag.c_str());
  }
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
      "replay",
      "Localize the tags of a recorded stereo sequence (nbv's own or EuRoC/ASL layout, or a ROS 1 "
      "bag)");
  sub->add_option("SEQ", a->sequence, "Sequence folder, or a ROS 1 bag (RUN.bag)")->required();
  sub->add_option("--left", a->left_topic,
                  "ROS 1 bags: the left image topic (default: found by the usual names, "
                  "/cam0 + /cam1 or left + right)");
  sub->add_option("--right", a->right_topic, "ROS 1 bags: the right image topic");
  sub->add_option("--poses", a->poses_topic,
                  "ROS 1 bags: the rig's poses, a geometry_msgs/PoseStamped, nav_msgs/Odometry or "
                  "tf2_msgs/TFMessage topic (x, y and the yaw of the body's x axis, interpolated "
                  "at each frame; default: the rig stays at the origin)");
  sub->add_option("--poses-frame", a->poses_frame,
                  "ROS 1 bags, --poses /tf: the child frame whose transform is the rig's pose");
  sub->add_option("--tags-bag", a->tags_bag,
                  "Also write the tags' positions with covariance as a ROS 1 bag "
                  "(geometry_msgs/PoseWithCovarianceStamped on /nbv/tag_<id>)")
      ->check(kNonEmptyPath);
  sub->add_option("--pair-tolerance-ms", a->pair_tolerance_ms,
                  "ROS 1 bags: largest difference of header stamps between a left and a right "
                  "image of one pair, milliseconds")
      ->check(inRange(0.0, 1000.0));
  sub->add_option("--rig", a->rig,
                  "Rig: a file, a pair A,B or a folder, any format nbv rig reads (default: "
                  "SEQ/rig.yaml, else SEQ/mav0/cam0+cam1/sensor.yaml)");
  a->bundle.add(sub, true);
  sub->add_option("--calibration-sd", a->calibration_sd,
                  "The calibration's standard deviations the fusions consider: none (or 0), "
                  "default, KEY=VALUE,... (calibration_sd keys, others 0) or a YAML file with a "
                  "calibration_sd map (default: the rig file's calibration_sd; none for a "
                  "recording of nbv run without it; else the stated default)");
  sub->add_option("--odometry-sd", a->odometry_sd,
                  "The drift deviations of the odometry that gave the poses: none (or 0), "
                  "scale_drift=S,heading_drift_deg_per_m=H or a file with an odometry_sd map "
                  "(default: SEQ/odometry.yaml, else none: the poses taken as exact)");
  a->session.add(sub);
  sub->callback([a, exit_code] { *exit_code = runReplay(*a); });
}

}  // namespace nbv::app
