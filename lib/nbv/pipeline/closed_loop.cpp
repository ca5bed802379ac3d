#include "nbv/pipeline/closed_loop.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/render/camera_renderer.hpp"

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

/// Renders the whole image of one eye into out->image (timed).
bool renderFull(CameraRenderer& renderer, const Pose2& pose, Eye eye, EyeResult* out) {
  const auto t0 = Clock::now();
  out->ok = renderer.render(pose, eye, &out->image, &out->why);
  out->render_s += since(t0);
  ++out->full_renders;
  return out->ok;
}

/// Renders and detects one eye. windowed: when the eye's tracker will read windows only, only
/// they are rendered; should a window lose its tag, the whole image is rendered and detected,
/// exactly as TagTracker::detect() does on a whole image. Both paths make the same detector calls
/// on the same pixels, so the detections are the same.
void senseEye(CameraRenderer& renderer, Session& session, const Pose2& pose, Eye eye, bool windowed,
              EyeResult* out) {
  TagTracker& tracker = session.tracker(eye);
  const cv::Size size(renderer.scene().rig.image_width, renderer.scene().rig.image_height);
  const std::vector<cv::Rect> windows =
      windowed ? tracker.nextWindows(size) : std::vector<cv::Rect>();
  if (windows.empty()) {
    if (!renderFull(renderer, pose, eye, out)) return;
    const auto t0 = Clock::now();
    out->detections = session.detectEye(eye, out->image);
    out->detect_s += since(t0);
    return;
  }
  auto t0 = Clock::now();
  out->ok = renderer.renderWindows(pose, eye, windows, &out->image, &out->why);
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
  if (!renderFull(renderer, pose, eye, out)) return;  // a lost tag: look everywhere
  t0 = Clock::now();
  out->detections = tracker.detectFull(out->image);
  out->detect_s += since(t0);
}

/// Whether the loop may render windows only: not when the images are an output.
bool windowRender(const RunOptions& opt) {
  return opt.window_render && opt.record_dir.empty() && opt.session.dump_every <= 0 &&
         !opt.session.frame_sink;
}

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
  return so;
}

/// Each eye's renderer, and the recorder when the pairs are saved.
struct LoopIo {
  std::unique_ptr<CameraRenderer> left, right;
  std::unique_ptr<SequenceWriter> recorder;
  EyeResult left_frame, right_frame;
};

bool openLoopIo(const RunOptions& opt, LoopIo* io, std::string* why) {
  io->left = CameraRenderer::create(opt.scene, why);
  if (!io->left) return false;
  io->right = CameraRenderer::create(opt.scene, why);
  if (!io->right) return false;
  if (opt.record_dir.empty()) return true;
  std::vector<std::pair<int, Vec2>> targets;
  for (const SceneTag& t : opt.scene.tags) targets.emplace_back(t.id, t.position);
  RigFile rf;
  rf.rig = opt.scene.rig;
  io->recorder = SequenceWriter::create(opt.record_dir, rf, &targets, why);
  // The detector noise model of the run, so that a replay of these renders uses it too.
  return io->recorder != nullptr &&
         saveDetectorNoise((std::filesystem::path(opt.record_dir) / kSequenceNoiseFile).string(),
                           opt.session.detector_noise, nullptr, why);
}

/// One frame at *pose: both eyes rendered and detected (in parallel unless told otherwise),
/// recorded, fused and planned; *pose becomes the next best view.
bool loopFrame(int frame, const RunOptions& opt, LoopIo& io, Session& session, bool windowed,
               Pose2* pose, RunStats* st, std::string* why) {
  const auto t_sense = Clock::now();
  EyeResult &left = io.left_frame, &right = io.right_frame;
  left.reset();
  right.reset();
  if (opt.parallel_eyes) {
    std::thread worker([&] { senseEye(*io.right, session, *pose, Eye::Right, windowed, &right); });
    senseEye(*io.left, session, *pose, Eye::Left, windowed, &left);
    worker.join();
  } else {
    senseEye(*io.left, session, *pose, Eye::Left, windowed, &left);
    senseEye(*io.right, session, *pose, Eye::Right, windowed, &right);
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
  *pose = rep.plan.pose;
  ++st->frames;
  return true;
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
  LoopIo io;
  if (!openLoopIo(opt, &io, why)) return false;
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
    ok = loopFrame(frame, opt, io, *session, windowed, &pose, &st, why);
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
  ok = endSession(*session, loopSummary(st), ok, why);
  if (stats) *stats = st;
  return ok;
}

}  // namespace nbv
