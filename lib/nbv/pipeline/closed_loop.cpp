#include "nbv/pipeline/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "nbv/io/csv.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/io/shared_errors_file.hpp"
#include "nbv/io/world_file.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv/render/image_model.hpp"

namespace nbv {
namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// One eye's frame: its image, detections and times. The loop keeps one per eye, so the image's
/// buffer is reused from frame to frame.
struct EyeResult {
  cv::Mat image;
  cv::Mat render;  ///< the render before the world's image model (not the ideal world's)
  std::vector<TagDetection> detections;
  double render_s = 0, detect_s = 0;
  int full_renders = 0, window_renders = 0;
  bool ok = true;
  std::string why;
  /// A new frame: everything but the image's buffer.
  void reset() {
    detections.clear();
    render_s = detect_s = 0;
    full_renders = window_renders = 0;
    ok = true;
    why.clear();
  }
};

/// What the world adds to one eye's frame: the image model at a frame (nullptr: none).
struct EyeWorld {
  const ImageModel* model = nullptr;
  std::uint64_t frame = 0;
};

/// Renders the whole image of one eye into out->image (timed), through the image model if any.
bool renderFull(CameraRenderer& renderer, const Pose2& pose, Eye eye, const EyeWorld& world,
                EyeResult* out) {
  const auto t0 = Clock::now();
  if (!world.model) {
    out->ok = renderer.render(pose, eye, &out->image, &out->why);
  } else {
    out->ok = renderer.render(pose, eye, &out->render, &out->why);
    if (out->ok) applyImageModel(*world.model, world.frame, out->render, {}, &out->image);
  }
  out->render_s += since(t0);
  ++out->full_renders;
  return out->ok;
}

/// Renders the windows of one eye into out->image. Through an image model, the windows are
/// rendered grown by its margin and the model fills the windows: their pixels are those of
/// renderFull, bit for bit, and every other pixel is 0 as without a model.
bool renderWindowed(CameraRenderer& renderer, const Pose2& pose, Eye eye,
                    const std::vector<cv::Rect>& windows, const EyeWorld& world, EyeResult* out) {
  if (!world.model) return renderer.renderWindows(pose, eye, windows, &out->image, &out->why);
  const cv::Size size(renderer.scene().rig.image_width, renderer.scene().rig.image_height);
  const int m = world.model->margin(size.width, size.height);
  std::vector<cv::Rect> grown;
  for (const cv::Rect& w : windows)
    grown.push_back(cv::Rect(w.x - m, w.y - m, w.width + 2 * m, w.height + 2 * m));
  if (!renderer.renderWindows(pose, eye, grown, &out->render, &out->why)) return false;
  applyImageModel(*world.model, world.frame, out->render, windows, &out->image);
  return true;
}

/// Renders and detects one eye. windowed: when the eye's tracker will read windows only, only
/// they are rendered; should a window lose its tag, the whole image is rendered and detected,
/// exactly as TagTracker::detect() does on a whole image. Both paths make the same detector calls
/// on the same pixels, so the detections are the same.
void senseEye(CameraRenderer& renderer, Session& session, const Pose2& pose, Eye eye, bool windowed,
              const EyeWorld& world, EyeResult* out) {
  TagTracker& tracker = session.tracker(eye);
  const cv::Size size(renderer.scene().rig.image_width, renderer.scene().rig.image_height);
  const std::vector<cv::Rect> windows =
      windowed ? tracker.nextWindows(size) : std::vector<cv::Rect>();
  if (windows.empty()) {
    if (!renderFull(renderer, pose, eye, world, out)) return;
    const auto t0 = Clock::now();
    out->detections = session.detectEye(eye, out->image);
    out->detect_s += since(t0);
    return;
  }
  auto t0 = Clock::now();
  out->ok = renderWindowed(renderer, pose, eye, windows, world, out);
  out->render_s += since(t0);
  ++out->window_renders;
  if (!out->ok) return;
  t0 = Clock::now();
  std::optional<std::vector<TagDetection>> found = tracker.detectInWindows(out->image);
  out->detect_s += since(t0);
  if (found) {
    out->detections = std::move(*found);
    return;
  }
  if (!renderFull(renderer, pose, eye, world, out)) return;  // a lost tag: look everywhere
  t0 = Clock::now();
  out->detections = tracker.detectFull(out->image);
  out->detect_s += since(t0);
}

/// Whether the loop may render windows only: not when the images are an output.
bool windowRender(const RunOptions& opt) {
  return opt.window_render && opt.record_dir.empty() && opt.session.dump_every <= 0 &&
         !opt.session.frame_sink;
}

}  // namespace

// In a rendered world the world draws the true rig and odometry, so the fusions consider the
// world's stated deviations; the ideal world has none and its session is today's, bit for bit.
SharedErrors loopSharedErrors(const RunOptions& opt, std::string* source) {
  if (source) *source = opt.session.shared_source;
  if (opt.session.shared.active() || opt.world.isIdeal()) return opt.session.shared;
  if (source) *source = "world " + opt.world.name;
  return sharedErrorsOf(opt.world);
}

namespace {

/// The session's options for a scene: its rig, and its tags as the truth and the known ids.
SessionOptions sceneSessionOptions(const RunOptions& opt) {
  SessionOptions so = opt.session;
  so.rig = opt.scene.rig;
  so.truth.clear();
  std::vector<int> ids;
  for (const SceneTag& t : opt.scene.tags) {
    so.truth[t.id] = t.position;
    ids.push_back(t.id);
  }
  so.known_ids = ids;
  so.shared = loopSharedErrors(opt, &so.shared_source);
  return so;
}

/// Each eye's renderer, and the recorder when the pairs are saved.
struct LoopIo {
  std::unique_ptr<CameraRenderer> left, right;
  std::unique_ptr<SequenceWriter> recorder;
  EyeResult left_frame, right_frame;
};

/// The world of a loop that is not ideal: the scene's draw, the image models, the odometry and
/// the true pose beside the odometry's.
struct LoopWorld {
  WorldRealization realization;
  ImageModel left, right;
  bool images = false;                       ///< the image models do something
  std::optional<OdometryExecutor> odometry;  ///< empty: the motion is executed exactly
  Pose2 true_pose;
  std::unique_ptr<csv::Writer> trajectory;  ///< world_trajectory.csv
};

std::unique_ptr<LoopWorld> openLoopWorld(const RunOptions& opt, std::string* why) {
  if (opt.world.isIdeal()) return nullptr;
  auto w = std::make_unique<LoopWorld>();
  w->realization = realizeWorld(opt.world, opt.scene.rig, opt.world_scene_seed);
  w->left = imageModelOf(opt.world, w->realization, Eye::Left);
  w->right = w->left;  // the same optics (and warp table) with the right eye's noise
  w->right.eye = 1;
  w->images = !w->left.isIdentity();
  if (!opt.world.odometryIdeal()) w->odometry.emplace(opt.world.odometry, w->realization);
  w->true_pose = opt.scene.start;
  w->trajectory = csv::Writer::create(
      (std::filesystem::path(opt.session.out_dir) / "world_trajectory.csv").string(), false, why);
  if (!w->trajectory) return nullptr;
  w->trajectory->row({"frame", "x", "y", "theta", "true_x", "true_y", "true_theta"});
  return w;
}

bool openLoopIo(const RunOptions& opt, const LoopWorld* world, LoopIo* io, std::string* why) {
  // The renderers draw the true rig; the session keeps the scene's (the believed one).
  Scene drawn = opt.scene;
  if (world) drawn.rig = world->realization.truth;
  io->left = CameraRenderer::create(drawn, why);
  if (!io->left) return false;
  io->right = CameraRenderer::create(drawn, why);
  if (!io->right) return false;
  if (world)
    io->right->setEyeRotation(Eye::Right, world->realization.rig.right_pitch_rad,
                              world->realization.rig.right_yaw_rad);
  if (opt.record_dir.empty()) return true;
  std::vector<std::pair<int, Vec2>> targets;
  for (const SceneTag& t : opt.scene.tags) targets.emplace_back(t.id, t.position);
  RigFile rf;
  rf.rig = opt.scene.rig;
  // What the run considers goes with the recording, so that its replay considers the same
  // (replay_shared.hpp): the calibration's deviations in rig.yaml, the odometry's drift in
  // odometry.yaml. A run that considers nothing (the ideal world) writes neither: its recording
  // is today's, and a recording of nbv run without calibration_sd declares itself exact.
  const SharedErrors shared = sceneSessionOptions(opt).shared;
  if (shared.active()) rf.calibration_sd = shared.calibration;
  io->recorder = SequenceWriter::create(opt.record_dir, rf, &targets, why);
  if (!io->recorder) return false;
  if (shared.active() &&
      !saveOdometrySd((std::filesystem::path(opt.record_dir) / kSequenceOdometryFile).string(),
                      shared.odometry, why))
    return false;
  // The detector noise model of the run, so that a replay of these renders uses it too.
  return saveDetectorNoise((std::filesystem::path(opt.record_dir) / kSequenceNoiseFile).string(),
                           opt.session.detector_noise, nullptr, why);
}

/// One frame at *pose: both eyes rendered and detected (in parallel unless told otherwise),
/// recorded, fused and planned; *pose becomes the next best view. With a world, *pose is the
/// odometry's: the eyes render at world->true_pose, which then follows the executed command.
bool loopFrame(int frame, const RunOptions& opt, LoopIo& io, Session& session, bool windowed,
               LoopWorld* world, Pose2* pose, RunStats* st, std::string* why) {
  const auto t_sense = Clock::now();
  EyeResult &left = io.left_frame, &right = io.right_frame;
  left.reset();
  right.reset();
  const Pose2& at = world ? world->true_pose : *pose;
  const auto f = static_cast<std::uint64_t>(frame);
  const EyeWorld wl{world && world->images ? &world->left : nullptr, f};
  const EyeWorld wr{world && world->images ? &world->right : nullptr, f};
  if (opt.parallel_eyes) {
    std::thread worker([&] { senseEye(*io.right, session, at, Eye::Right, windowed, wr, &right); });
    senseEye(*io.left, session, at, Eye::Left, windowed, wl, &left);
    worker.join();
  } else {
    senseEye(*io.left, session, at, Eye::Left, windowed, wl, &left);
    senseEye(*io.right, session, at, Eye::Right, windowed, wr, &right);
  }
  st->sense_wall_s += since(t_sense);
  st->render_cpu_s += left.render_s + right.render_s;
  st->detect_cpu_s += left.detect_s + right.detect_s;
  st->full_renders += left.full_renders + right.full_renders;
  st->window_renders += left.window_renders + right.window_renders;
  if (!left.ok || !right.ok) {
    if (why)
      *why = "rendering frame " + std::to_string(frame) + ": " + (left.ok ? right.why : left.why);
    return false;
  }
  if (io.recorder && !io.recorder->write(frame, left.image, right.image, *pose, why)) return false;
  if (!left.detections.empty() || !right.detections.empty()) ++st->frames_with_detections;
  FrameReport rep;
  if (!session.processFrame(frame, *pose, left.image, right.image, left.detections,
                            right.detections, &rep, why))
    return false;
  if (opt.on_frame) opt.on_frame(frame, *pose, session);
  if (opt.on_report) opt.on_report(frame, *pose, world ? &world->true_pose : nullptr, rep);
  if (world) {
    csv::Writer& tr = *world->trajectory;
    tr.field(frame).field(pose->r.x()).field(pose->r.y()).field(pose->theta);
    tr.field(world->true_pose.r.x()).field(world->true_pose.r.y()).field(world->true_pose.theta);
    tr.endRow();
    if (!tr.flush(why)) return false;
    world->true_pose = world->odometry
                           ? world->odometry->execute(world->true_pose, *pose, rep.plan.pose)
                           : rep.plan.pose;
  }
  *pose = rep.plan.pose;
  ++st->frames;
  return true;
}

/// summary.json's "world" of a loop that is not ideal: the world, the scene's draw and the
/// odometry's error at the end (the last pose reached, the true one against the odometry's).
nlohmann::json worldSummary(const RunOptions& opt, const LoopWorld& w, const Pose2& odom) {
  nlohmann::json j = worldJson(opt.world);
  j["scene_seed"] = opt.world_scene_seed;
  j["realization"] = realizationJson(w.realization);
  j["final_pose_error"] = {{"position_m", (w.true_pose.r - odom.r).norm()},
                           {"heading_rad", wrapAngle(w.true_pose.theta - odom.theta)}};
  return j;
}

/// run's fields of summary.json: the loop's speed and whether it was stopped.
nlohmann::json loopSummary(const RunStats& st) {
  return {{"frames_per_second", st.fps()},
          {"stopped_early", st.stopped},
          {"renders", {{"full_image", st.full_renders}, {"windows", st.window_renders}}},
          {"wall_seconds",
           {{"loop", st.wall_s},
            {"render_and_detect", st.sense_wall_s},
            {"overhead_fraction",
             st.sense_wall_s > 0 ? (st.wall_s - st.sense_wall_s) / st.sense_wall_s : 0.0}}}};
}

}  // namespace

bool checkSteps(int steps, std::string* why) {
  if (steps >= 1) return true;
  if (why) *why = "the number of frames must be >= 1, got " + std::to_string(steps);
  return false;
}

bool checkStepInScene(const Scene& scene, double step_m, std::string* why) {
  double farthest = 0.0;
  for (const SceneTag& t : scene.tags)
    farthest = std::max(farthest, (t.position - scene.start.r).norm());
  std::ostringstream msg;
  if (!(step_m > 0.0) || !std::isfinite(step_m))
    msg << kPlannerStep << " must be positive, got " << 1e3 * step_m << " mm";
  else if (step_m > farthest && !scene.tags.empty())
    msg << kPlannerStep << ", " << 1e3 * step_m << " mm, is larger than the scene ("
        << 1e3 * farthest << " mm from the start to the farthest tag)";
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

bool checkFrameSize(const StereoRig& rig, const DetectorOptions& detector, std::string* why) {
  std::string bad;
  if (checkDetectableSize(rig.image_width, rig.image_height, detector.decimate, &bad)) return true;
  if (why) *why = "the rig's " + bad;
  return false;
}

bool runClosedLoop(const RunOptions& opt, const std::function<void(const RunProgress&)>& progress,
                   const std::atomic<bool>* stop, RunStats* stats, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  const auto t_start = Clock::now();
  if (!checkSteps(opt.steps, why)) return false;
  // Before the renderers and detectors allocate anything for the rig's size.
  if (!checkFrameSize(opt.scene.rig, opt.session.detector, why)) return false;
  if (!checkStepInScene(opt.scene, opt.session.planner.step_m, why)) return false;
  auto session = Session::create(sceneSessionOptions(opt), why);
  if (!session) return false;
  std::unique_ptr<LoopWorld> world;
  if (!opt.world.isIdeal()) {
    if (!opt.world.isValid(why)) return false;
    world = openLoopWorld(opt, why);
    if (!world) return false;
  }
  LoopIo io;
  if (!openLoopIo(opt, world.get(), &io, why)) return false;
  RunStats st;
  Pose2 pose = opt.scene.start;
  bool ok = true;
  const bool windowed = windowRender(opt);
  double last_progress = -1;
  for (int frame = 0; frame < opt.steps && ok; ++frame) {
    if (stop && stop->load()) {
      st.stopped = true;
      break;
    }
    ok = loopFrame(frame, opt, io, *session, windowed, world.get(), &pose, &st, why);
    const double elapsed = since(t_start);
    if (ok && progress && (elapsed - last_progress >= 0.5 || frame + 1 == opt.steps)) {
      last_progress = elapsed;
      progress({frame, opt.steps, session->distance(), session->meanTrace(),
                st.frames / std::max(elapsed, 1e-9), session->meanError()});
    }
  }
  st.wall_s = since(t_start);
  st.targets_localized = static_cast<int>(session->estimates().size());
  st.rejections = session->rejectionsWithFusion();
  session->times().render = st.render_cpu_s;
  session->times().detect = st.detect_cpu_s;
  nlohmann::json extra = loopSummary(st);
  if (world) extra["world"] = worldSummary(opt, *world, pose);
  if (ok && opt.before_summary) ok = opt.before_summary(&extra, why);
  ok = endSession(*session, extra, ok, why);
  if (stats) *stats = st;
  return ok;
}

}  // namespace nbv
