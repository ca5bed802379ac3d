#include "nbv/pipeline/closed_loop.hpp"

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "nbv/io/sequence.hpp"
#include "nbv/render/camera_renderer.hpp"

namespace nbv {
namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// One eye: its own OSMesa context and detector time.
struct EyeResult {
  cv::Mat image;
  std::vector<TagDetection> detections;
  double render_s = 0, detect_s = 0;
  bool ok = true;
  std::string why;
};

void senseEye(CameraRenderer& renderer, Session& session, const Pose2& pose, Eye eye,
              EyeResult* out) {
  auto t0 = Clock::now();
  out->ok = renderer.render(pose, eye, &out->image, &out->why);
  out->render_s = since(t0);
  if (!out->ok) return;
  t0 = Clock::now();
  out->detections = session.detectEye(eye, out->image);
  out->detect_s = since(t0);
}
}  // namespace

bool runClosedLoop(const RunOptions& opt, const std::function<void(const RunProgress&)>& progress,
                   const std::atomic<bool>* stop, RunStats* stats, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  const auto t_start = Clock::now();
  SessionOptions so = opt.session;
  so.rig = opt.scene.rig;
  so.truth.clear();
  std::vector<int> ids;
  std::vector<std::pair<int, Vec2>> targets;
  for (const SceneTag& t : opt.scene.tags) {
    so.truth[t.id] = t.position;
    ids.push_back(t.id);
    targets.emplace_back(t.id, t.position);
  }
  so.known_ids = ids;
  if (opt.steps < 1) {
    *why = "--steps must be >= 1, got " + std::to_string(opt.steps);
    return false;
  }
  auto session = Session::create(so, why);
  if (!session) return false;
  auto left_renderer = CameraRenderer::create(opt.scene, why);
  if (!left_renderer) return false;
  auto right_renderer = CameraRenderer::create(opt.scene, why);
  if (!right_renderer) return false;
  std::unique_ptr<SequenceWriter> recorder;
  if (!opt.record_dir.empty()) {
    RigFile rf;
    rf.rig = opt.scene.rig;
    recorder = SequenceWriter::create(opt.record_dir, rf, &targets, why);
    if (!recorder) return false;
  }
  RunStats st;
  Pose2 pose = opt.scene.start;
  bool ok = true;
  double last_progress = -1;
  for (int frame = 0; frame < opt.steps; ++frame) {
    if (stop && stop->load()) {
      st.stopped = true;
      break;
    }
    const auto t_sense = Clock::now();
    EyeResult left, right;
    std::thread worker([&] { senseEye(*right_renderer, *session, pose, Eye::Right, &right); });
    senseEye(*left_renderer, *session, pose, Eye::Left, &left);
    worker.join();
    st.sense_wall_s += since(t_sense);
    st.render_cpu_s += left.render_s + right.render_s;
    st.detect_cpu_s += left.detect_s + right.detect_s;
    if (!left.ok || !right.ok) {
      *why = "rendering frame " + std::to_string(frame) + ": " + (left.ok ? right.why : left.why);
      ok = false;
      break;
    }
    if (recorder && !recorder->write(frame, left.image, right.image, pose, why)) {
      ok = false;
      break;
    }
    if (!left.detections.empty() || !right.detections.empty()) ++st.frames_with_detections;
    FrameReport rep;
    if (!session->processFrame(frame, pose, left.image, right.image, left.detections,
                               right.detections, &rep, why)) {
      ok = false;
      break;
    }
    pose = rep.plan.pose;
    ++st.frames;
    const double elapsed = since(t_start);
    if (progress && (elapsed - last_progress >= 0.5 || frame + 1 == opt.steps)) {
      last_progress = elapsed;
      progress({frame, opt.steps, session->distance(), session->meanTrace(),
                st.frames / std::max(elapsed, 1e-9), session->meanError()});
    }
  }
  st.wall_s = since(t_start);
  session->times().render = st.render_cpu_s;
  session->times().detect = st.detect_cpu_s;
  nlohmann::json extra{
      {"frames_per_second", st.fps()},
      {"stopped_early", st.stopped},
      {"wall_seconds",
       {{"loop", st.wall_s},
        {"render_and_detect", st.sense_wall_s},
        {"overhead_fraction",
         st.sense_wall_s > 0 ? (st.wall_s - st.sense_wall_s) / st.sense_wall_s : 0.0}}}};
  ok = endSession(*session, extra, ok, why);
  if (stats) *stats = st;
  return ok;
}

}  // namespace nbv
