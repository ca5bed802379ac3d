// The closed loop on rendered scenes (`nbv run`): render -> detect -> triangulate -> fuse -> next
// best view -> move -> render. Each eye is rendered and detected on its own thread; when the tag
// tracker knows where the tags are, only its windows are rendered.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <string>

#include "nbv/pipeline/session.hpp"
#include "nbv/scene/scene.hpp"
#include "nbv/sim/world.hpp"

namespace nbv {

struct RunOptions {
  Scene scene;
  SessionOptions session;  ///< rig, truth and known ids are taken from the scene
  int steps = 1500;        ///< observations (frames), the first from the scene's start pose
  std::string record_dir;  ///< when set, the raw pairs are saved as a sequence (nbv layout,
                           ///< lib/CONVENTIONS.md)
  /// Each eye rendered and detected on its own thread; false: one after the other (a study that
  /// runs several loops side by side keeps one thread per loop).
  bool parallel_eyes = true;
  /// When set, called after each frame is processed, with the pose it was observed from (the
  /// session's estimates then include it).
  std::function<void(int frame, const Pose2& pose, const Session& session)> on_frame;
  /// When set, called after each frame is processed with its report (the associated detections,
  /// their corners) and, in a world that is not ideal, the true pose it was rendered at (else
  /// nullptr: the pose is the true one): what the bundle adjustment collects.
  std::function<void(int frame, const Pose2& pose, const Pose2* true_pose, const FrameReport&)>
      on_report;
  /// When set, called once before summary.json is written; its members join summary.json's (the
  /// bundle adjustment's figures). False with *why fails the run like a failed write.
  std::function<bool(nlohmann::json* extra, std::string* why)> before_summary;
  /// Render only the windows the tag tracker will read when it has them (lib/doc/performance.md);
  /// false renders every frame whole (`--render-whole`). Whole frames are rendered anyway when the
  /// images are an output (record_dir, session.dump_every, session.frame_sink). The observations
  /// are the same either way: the windows' pixels are the whole frame's.
  bool window_render = true;
  /// The world's error sources (lib/doc/world.md): the scene's rig is the believed rig (the
  /// session's); the renderers draw the true rig of the scene's draw, at the true pose the noisy
  /// odometry reaches, through the image model. The ideal world (the default) is today's loop,
  /// bit for bit; any other adds "world" to summary.json and writes world_trajectory.csv.
  World world;
  std::uint64_t world_scene_seed = 0;  ///< the scene's draw of the world (the study: its index)
};

struct RunProgress {
  int frame = 0, frames = 0;
  double distance_m = 0, mean_trace = 0, fps = 0, mean_error_m = 0;
};

struct RunStats {
  int frames = 0;
  double wall_s = 0;        ///< the whole loop
  double sense_wall_s = 0;  ///< rendering and detecting both eyes (wall clock, in parallel)
  double render_cpu_s = 0;  ///< sum over eyes
  double detect_cpu_s = 0;  ///< sum over eyes
  /// Images rendered whole and images rendered as windows only, both eyes (an image whose windows
  /// lost a tag is rendered again whole: it counts in both).
  int full_renders = 0, window_renders = 0;
  bool stopped = false;  ///< interrupted by *stop
  /// Frames where either eye detected a tag.
  int frames_with_detections = 0;
  int targets_localized = 0;  ///< tags with an estimate at the end
  /// Rejected detections by reason (stereo_association's names, e.g. "non_positive_disparity"),
  /// and the observations the driving fusion refused (Session::rejectionsWithFusion).
  std::map<std::string, int> rejections;
  double fps() const { return wall_s > 0 ? frames / wall_s : 0; }
};

/// The loop's frame count must be >= 1: false with *why (in terms of the value) otherwise.
bool checkSteps(int steps, std::string* why);

/// The most travel between observations must be positive and at most the distance from the
/// scene's start to its farthest tag (the same rule as simulate's): false with *why (starting
/// with kPlannerStep, "the step") otherwise.
bool checkStepInScene(const Scene& scene, double step_m, std::string* why);

/// The size and sanity layer in front of the renderer and the detector: the rig's image must be
/// detectable at this decimation (checkDetectableSize: at least kMinDetectSide px per side after
/// decimation, at most kMaxFramePixels px). False with *why = "the rig's image WxH px is ...".
bool checkFrameSize(const StereoRig& rig, const DetectorOptions& detector, std::string* why);

/// The shared errors the loop's fusions consider (lib/doc/fusions.md, "Shared errors: where the
/// uncertainty comes from"): the session's when it states them (a rig file's calibration_sd),
/// else the world's stated deviations; none in the ideal world. With *source, where they came
/// from. The bundle adjustment's prior is the same.
SharedErrors loopSharedErrors(const RunOptions& options, std::string* source = nullptr);

/// Runs the loop, writing the session's outputs (and the recording) as it goes; summary.json at
/// the end, also when stopped early through *stop. False with *why when rendering or writing fails
/// (what was computed up to then is written).
bool runClosedLoop(const RunOptions& options,
                   const std::function<void(const RunProgress&)>& progress,
                   const std::atomic<bool>* stop, RunStats* stats, std::string* why);

}  // namespace nbv
