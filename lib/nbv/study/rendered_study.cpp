#include "nbv/study/rendered_study.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "nbv/io/world_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv/study/rendered_study_report.hpp"
#if NBV_WITH_BUNDLE
#include "nbv/bundle/bundle_loop.hpp"
#endif

namespace nbv {
namespace fs = std::filesystem;

namespace {

bool isGradient(Method m) {
  return objectiveOf(m).has_value();
}

/// One closed loop of the study: scene (index into the run's scenes), fusion and method indices.
struct Job {
  int scene = 0;
  std::size_t fusion = 0, method = 0;
};

/// The folder of one run's session files under the scratch folder.
std::string runFolder(const RenderedStudyOptions& opt, int scene, Method m, Fusion f) {
  return (fs::path(opt.scratch_dir) /
          ("scene" + std::to_string(scene) + "-" + toString(m) + "-" + toString(f)))
      .string();
}

/// Each tag's error and NEES (scene order) from the session's estimates after one frame.
void recordFrame(const Scene& scene, const Pose2& pose, const Session& session, RenderedRun* run) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> err(scene.tags.size(), nan), q(scene.tags.size(), nan);
  const auto& est = session.estimates();
  for (std::size_t i = 0; i < scene.tags.size(); ++i) {
    const auto e = est.find(scene.tags[i].id);
    if (e == est.end()) continue;
    const Vec2 d = e->second.mean - scene.tags[i].position;
    err[i] = d.norm();
    q[i] = nees(d, e->second.cov);
  }
  run->poses.push_back(pose);
  run->distance_m.push_back(session.distance());
  run->error_m.push_back(std::move(err));
  run->nees.push_back(std::move(q));
}

#if NBV_WITH_BUNDLE
/// study --bundle: the bundle adjustment on the frames so far, evaluated per tag (scene order).
RenderedBundleCheckpoint bundleCheckpoint(const Scene& scene,
                                          const std::vector<BundleFrame>& frames,
                                          const BundleOptions& o) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  RenderedBundleCheckpoint c;
  c.frame = static_cast<int>(frames.size());
  c.error_m.assign(scene.tags.size(), nan);
  c.nees.assign(scene.tags.size(), nan);
  BundleResult r;
  std::string why;
  if (!bundleAdjust(frames, o, &r, {}, &why)) {
    c.error = why.empty() ? "no estimate" : why;
    // A CSV field of bundle_per_scene.csv and raw/bundle.csv (written unquoted).
    std::replace_if(
        c.error.begin(), c.error.end(),
        [](char ch) { return ch == ',' || ch == '\n' || ch == '\r'; }, ';');
    return c;
  }
  for (std::size_t i = 0; i < scene.tags.size(); ++i)
    for (const BundleTag& t : r.tags) {
      if (t.id != scene.tags[i].id) continue;
      const Vec2 d = t.position - scene.tags[i].position;
      c.error_m[i] = d.norm();
      c.nees[i] = nees(d, t.covariance);
    }
  c.keyframes = r.keyframes;
  c.iterations = r.iterations;
  c.rms_px = r.final_rms_px;
  c.baseline_rel = r.rig.baseline_rel;
  c.focal_rel = r.rig.focal_rel;
  c.baseline_sd = std::sqrt(std::max(0.0, r.rig.covariance(0, 0)));
  c.focal_sd = std::sqrt(std::max(0.0, r.rig.covariance(1, 1)));
  c.scale_drift = r.scale_drift;
  c.seconds = r.solve_s + r.covariance_s;
  return c;
}
#endif

struct LoopContext {
  const RenderedStudyOptions& opt;
  const std::atomic<bool>* stop;  ///< the study's own: raised on the caller's stop or a failure
  bool parallel_eyes;
  std::function<void()> on_frame;  ///< counts a frame for the progress
};

/// Runs one closed loop; *stopped when *stop ended it early. False with *why when it failed.
bool runLoop(const LoopContext& ctx, const Scene& scene, int scene_index, Method m, Fusion f,
             double baseline_step_m, RenderedRun* out, bool* stopped, std::string* why) {
  const auto t0 = std::chrono::steady_clock::now();
  RunOptions ro;
  ro.scene = scene;
  ro.steps = ctx.opt.steps;
  ro.parallel_eyes = ctx.parallel_eyes;
  ro.world = ctx.opt.world;
  ro.world_scene_seed = static_cast<std::uint64_t>(scene_index);
  ro.session = ctx.opt.sessionFor(f);
  ro.session.method = m;
  ro.session.fusion = f;
  if (!isGradient(m)) ro.session.planner.baseline_step_m = baseline_step_m;
  ro.session.out_dir = runFolder(ctx.opt, scene_index, m, f);
  out->method = m;
  out->fusion = f;
  out->baseline_step_m = isGradient(m) ? 0.0 : ro.session.planner.baseline_step_m;
  out->poses.reserve(ro.steps);
  ro.on_frame = [&](int, const Pose2& pose, const Session& session) {
    recordFrame(scene, pose, session, out);
    if (ctx.on_frame) ctx.on_frame();
  };
#if NBV_WITH_BUNDLE
  // study --bundle: what run --bundle collects (the corners, the odometry, the true pose), the
  // estimator run on the frames so far at each frame checkpoint.
  std::vector<BundleFrame> frames;
  BundleOptions bo;
  std::vector<int> checkpoints;
  if (ctx.opt.bundle.enabled) {
    BundleLoopSettings bs;
    bs.corner_px = ctx.opt.bundle.corner_px;
    bs.keyframe_px = ctx.opt.bundle.keyframe_px;
    // One thread per solve: the study's loops already fill the cores.
    bs.threads = 1;
    // The rig correction's prior: what the fusions consider.
    if (const SharedErrors considered = loopSharedErrors(ro); considered.active())
      bs.calibration = considered.calibration;
    bo = bundleLoopOptions(scene.rig, &scene, bs);
    checkpoints = renderedFrameCheckpoints(ro.steps);
    frames.reserve(ro.steps);
    ro.on_report = [&](int frame, const Pose2& pose, const Pose2* true_pose,
                       const FrameReport& rep) {
      frames.push_back(bundleFrameOf(frame, &pose, true_pose ? true_pose : &pose, rep));
      if (std::find(checkpoints.begin(), checkpoints.end(), static_cast<int>(frames.size())) !=
          checkpoints.end())
        out->bundle.push_back(bundleCheckpoint(scene, frames, bo));
    };
  }
#endif
  RunStats stats;
  const bool ok = runClosedLoop(ro, {}, ctx.stop, &stats, why);
  std::error_code ec;
  fs::remove_all(ro.session.out_dir, ec);
  if (!ok) {
    if (why)
      *why = "scene " + std::to_string(scene_index) + ", " + toString(m) + " with " + toString(f) +
             ": " + *why;
    return false;
  }
  out->frames_with_detections = stats.frames_with_detections;
  *stopped = stats.stopped || static_cast<int>(out->poses.size()) < ro.steps;
  out->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return true;
}

}  // namespace

bool renderedStudyBundleSupported() {
  return NBV_WITH_BUNDLE != 0;
}

SessionOptions RenderedStudyOptions::sessionFor(Fusion f) const {
  const auto it = sessions.find(f);
  SessionOptions s = it == sessions.end() ? SessionOptions{} : it->second;
  s.fusion = f;
  return s;
}

bool RenderedStudyOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  std::string sub;
  if (scenes < 1)
    msg << kRenderedScenes << " must be >= 1, got " << scenes;
  else if (first_scene < 0)
    msg << kRenderedFirstScene << " must be >= 0, got " << first_scene;
  else if (first_scene > std::numeric_limits<int>::max() - scenes)
    msg << kRenderedFirstScene << " + " << kRenderedScenes << " must stay below "
        << std::numeric_limits<int>::max() << ", got " << first_scene << " + " << scenes;
  else if (!checkSteps(steps, &sub))
    msg << kRenderedSteps << " must be >= 1, got " << steps;
  else if (scene_list.empty() && (layout.n_targets < 1 || layout.n_targets > 50))
    msg << kRenderedTargets << " must be in [1, 50] (every tag must be visible and unoccluded "
        << "from the start), got " << layout.n_targets;
  else if (scene_list.empty() && !(layout.tag_size_m > 0.0 && layout.tag_size_m < 1.0))
    msg << kRenderedTagSize << " must be in (0, 1) m, got " << layout.tag_size_m;
  else if (threads < 0)
    msg << kRenderedThreads << " must be >= 0, got " << threads;
  else if (methods.empty())
    msg << "no method given";
  else if (fusions.empty())
    msg << "no fusion given";
  else if (!scene_list.empty() && first_scene + scenes > static_cast<int>(scene_list.size()))
    msg << kRenderedFirstScene << " + " << kRenderedScenes << " must be at most the "
        << scene_list.size() << " " << kRenderedSceneList << ", got " << first_scene << " + "
        << scenes;
  else if (scene_names.size() != scene_list.size())
    msg << "every scene of the list needs a name";
  else if (scratch_dir.empty())
    msg << "no scratch folder given";
  else if (!world.isValid(&sub))
    msg << "world " << world.name << ": " << sub;
  else if (bundle.enabled && !renderedStudyBundleSupported())
    msg << "the bundle adjustment is not in this build (it needs Ceres)";
  else if (bundle.enabled && !(bundle.corner_px > 0 && bundle.keyframe_px >= 0))
    msg << "the bundle's corner noise must be > 0 and its keyframe motion >= 0";
  else {
    for (Fusion f : fusions) {
      SessionOptions s = sessionFor(f);
      s.rig = paperBaseScene().rig;
      if (!s.isValid(&sub)) {
        msg << toString(f) << ": " << sub;
        break;
      }
    }
    if (msg.str().empty()) return true;
  }
  if (why) *why = msg.str();
  return false;
}

nlohmann::json RenderedStudyOptions::parameters() const {
  nlohmann::json methods_j = nlohmann::json::array(), fusions_j = nlohmann::json::array();
  for (Method m : methods) methods_j.push_back(toString(m));
  nlohmann::json per_fusion = nlohmann::json::object();
  for (Fusion f : fusions) {
    fusions_j.push_back(toString(f));
    const SessionOptions s = sessionFor(f);
    const FlowOptions& flow = s.planner.flow;
    per_fusion[toString(f)] = {
        {"pixels", toString(s.pixels)},
        {"rho", flow.rho},
        {"flow", toString(s.planner.flow_mode)},
        {"prediction", toString(s.planner.prediction)},
        {"step_m", s.planner.step_m},
        {"baseline_step_m_without_gradient_method", s.planner.baseline_step_m},
        {"sigma_left_px", s.noise.sigma_left},
        {"sigma_right_px", s.noise.sigma_right},
        {"cell_margin_px", s.cells.margin_px},
        {"cell_max_range_m", s.cells.max_range_m},
        {"cell_max_vertices", s.cells.max_vertices},
        {"cell_history", s.cells.history},
        {"cell_recovery_widen_px", s.cells.recovery_widen_px},
        {"detector_family", s.detector.family},
        {"detector_decimate", s.detector.decimate},
        {"detector_blur_sigma", s.detector.blur_sigma},
        {"detector_fit_edges", s.detector.fit_edges},
        {"detector_min_decision_margin", s.detector.min_decision_margin},
        {"tracker", s.tracker.enabled},
        {"detector_noise", s.detector_noise_source},
        {"detector_noise_sigma_bias_px", s.detector_noise.sigma_bias_px},
        {"detector_noise_phi_bias", s.detector_noise.phi_bias},
        {"oracle_objective", toString(s.planner.oracle_objective)}};
  }
  nlohmann::json p{{"nbv_version", NBV_VERSION}, {"world", "rendered"}, {"methods", methods_j},
                   {"fusions", fusions_j},       {"steps", steps},      {"sessions", per_fusion}};
  if (!world.isIdeal()) p["error_world"] = worldJson(world);
  if (bundle.enabled)
    p["bundle"] = {{"corner_px", bundle.corner_px}, {"keyframe_px", bundle.keyframe_px}};
  if (scene_list.empty()) {
    p["targets"] = layout.n_targets;
    p["tag_size_m"] = layout.tag_size_m;
    p["layout_radius_m"] = layout.radius_m;
  } else {
    std::size_t most = 0;
    for (const Scene& s : scene_list) most = std::max(most, s.tags.size());
    p["targets"] = most;  // the columns of raw/frames.csv
    p["scene_files"] = scene_names;
  }
  return p;
}

std::optional<Scene> studyScene(const RenderedStudyOptions& opt, int index, std::string* why) {
  if (!opt.scene_list.empty()) {
    if (index >= 0 && index < static_cast<int>(opt.scene_list.size())) return opt.scene_list[index];
    if (why) *why = "scene " + std::to_string(index) + ": not in the list";
    return std::nullopt;
  }
  RandomSceneOptions o = opt.layout;
  o.seed = static_cast<std::uint64_t>(index);
  auto s = randomScene(o, paperBaseScene(), why);
  if (!s && why) *why = "scene " + std::to_string(index) + ": " + *why;
  if (s) s->name = "random-" + std::to_string(index);
  return s;
}

bool runRenderedStudy(const RenderedStudyOptions& opt,
                      const std::function<void(const RenderedProgress&)>& progress,
                      const std::atomic<bool>* stop, std::vector<RenderedScene>* result,
                      std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  if (!opt.isValid(why)) return false;
  const std::size_t nm = opt.methods.size(), nf = opt.fusions.size();
  std::vector<Scene> scenes;
  std::vector<RenderedScene> out(opt.scenes);
  for (int s = 0; s < opt.scenes; ++s) {
    auto scene = studyScene(opt, opt.first_scene + s, why);
    if (!scene) return false;
    out[s].scene = opt.first_scene + s;
    out[s].tags = scene->tags;
    if (!opt.world.isIdeal())
      out[s].world = realizationJson(
          realizeWorld(opt.world, scene->rig, static_cast<std::uint64_t>(opt.first_scene + s)));
    out[s].runs.resize(nf * nm);
    scenes.push_back(std::move(*scene));
  }
  // Scene-major, gradient methods before the baselines that travel as far as they do.
  std::vector<Job> jobs;
  for (int s = 0; s < opt.scenes; ++s)
    for (std::size_t f = 0; f < nf; ++f)
      for (std::size_t m = 0; m < nm; ++m) jobs.push_back({s, f, m});
  enum State { kWaiting, kRunning, kDone, kDropped };
  std::vector<State> state(jobs.size(), kWaiting);
  auto runOf = [&](const Job& j) -> RenderedRun& {
    return out[j.scene].runs[j.fusion * nm + j.method];
  };
  // The gradient jobs a baseline job waits for: the same scene and fusion.
  auto depsOf = [&](std::size_t j) {
    std::vector<std::size_t> d;
    if (isGradient(opt.methods[jobs[j].method])) return d;
    const std::size_t first = j - jobs[j].method;
    for (std::size_t m = 0; m < nm; ++m)
      if (isGradient(opt.methods[m])) d.push_back(first + m);
    return d;
  };

  const unsigned hw = std::max(1u, std::thread::hardware_concurrency());
  const int threads =
      std::min(static_cast<int>(jobs.size()), opt.threads > 0 ? opt.threads : static_cast<int>(hw));
  std::mutex mu;
  std::condition_variable cv;
  bool failed = false;
  RenderedProgress prog;
  prog.runs = static_cast<int>(jobs.size());
  prog.frames = static_cast<long>(jobs.size()) * opt.steps;
  std::atomic<bool> halt{false};
  LoopContext ctx{opt, &halt, threads == 1, [&] {
                    if (stop && stop->load()) halt.store(true);
                    std::lock_guard<std::mutex> lock(mu);
                    ++prog.frames_done;
                    if (progress) progress(prog);
                  }};

  auto worker = [&] {
    std::unique_lock<std::mutex> lk(mu);
    for (;;) {
      if (failed || halt.load() || (stop && stop->load())) return;
      std::size_t pick = jobs.size();
      bool waiting = false;
      for (std::size_t j = 0; j < jobs.size() && pick == jobs.size(); ++j) {
        if (state[j] != kWaiting) continue;
        bool ready = true;
        for (std::size_t d : depsOf(j)) {
          if (state[d] == kDropped) state[j] = kDropped;
          ready = ready && state[d] == kDone;
        }
        if (state[j] == kWaiting && ready) pick = j;
        waiting = waiting || state[j] == kWaiting;
      }
      if (pick == jobs.size()) {
        if (!waiting) return;
        cv.wait(lk);
        continue;
      }
      const Job job = jobs[pick];
      state[pick] = kRunning;
      double baseline = opt.sessionFor(opt.fusions[job.fusion]).planner.baseline_step_m;
      const auto deps = depsOf(pick);
      if (!deps.empty()) {
        double farthest = 0.0;
        for (std::size_t d : deps) {
          const RenderedRun& g = runOf(jobs[d]);
          if (!g.distance_m.empty()) farthest = std::max(farthest, g.distance_m.back());
        }
        baseline = opt.steps > 1 ? farthest / (opt.steps - 1) : baseline;
      }
      lk.unlock();
      RenderedRun run;
      bool stopped = false;
      std::string job_why;
      const bool ok =
          runLoop(ctx, scenes[job.scene], opt.first_scene + job.scene, opt.methods[job.method],
                  opt.fusions[job.fusion], baseline, &run, &stopped, &job_why);
      lk.lock();
      if (!ok && !failed) {
        failed = true;
        halt.store(true);  // the other loops stop too
        *why = job_why;
      }
      state[pick] = ok && !stopped ? kDone : kDropped;
      if (state[pick] == kDone) {
        runOf(job) = std::move(run);
        ++prog.runs_done;
        if (progress) progress(prog);
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  {
    std::lock_guard<std::mutex> lock(mu);
    cv.notify_all();
  }
  for (auto& t : pool) t.join();
  if (failed) return false;
  // The finished scenes before the first unfinished one.
  std::size_t k = 0;
  for (; k < out.size(); ++k) {
    bool done = true;
    for (std::size_t j = k * nf * nm; j < (k + 1) * nf * nm; ++j) done = done && state[j] == kDone;
    if (!done) break;
  }
  out.resize(k);
  *result = std::move(out);
  return true;
}

}  // namespace nbv
