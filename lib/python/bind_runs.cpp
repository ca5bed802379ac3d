// Whole jobs from Python: nbv.run (runClosedLoop, as `nbv run`), nbv.study (runRenderedStudy and
// its files, as `nbv study`) and nbv.simulate (runStudy and its files, as `nbv simulate`). Each
// configures the library as the app's command does (app/cmd_run.cpp, cmd_study.cpp,
// cmd_simulate.cpp), runs on a worker thread without the GIL, and returns its results as Python
// objects with the paths of the files written. Ctrl-C stops the job as SIGINT stops the command:
// what was computed is written, then KeyboardInterrupt is raised.
#include <unistd.h>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <thread>

#include "convert.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv/scene/scene_layout.hpp"
#include "nbv/study/point_study.hpp"
#include "nbv/study/point_study_report.hpp"
#include "nbv/study/rendered_study_report.hpp"
#include "session_args.hpp"

namespace nbv::python {
namespace {

using namespace pybind11::literals;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// $NBV_DATA, else the data folder beside the module: <build>/share/nbv (a link to data/) from
/// <build>/python, <prefix>/share/nbv from <prefix>/lib/python3.X/*-packages.
std::string dataDir() {
  if (const char* env = std::getenv("NBV_DATA")) return env;
  const py::object file = py::module_::import("nbv").attr("__file__");
  fs::path dir = fs::path(std::string(py::str(file))).parent_path();
  for (int up = 0; up < 4; ++up, dir = dir.parent_path()) {
    std::error_code ec;
    if (fs::is_directory(dir / "share" / "nbv" / "scenes", ec))
      return (dir / "share" / "nbv").string();
  }
  return "data";
}

std::string pathOf(const py::handle& p) {
  return py::str(py::module_::import("os").attr("fspath")(p));
}

/// Refuses an output folder that exists and holds files, unless force (nbv's files there are then
/// overwritten); creates it. FileExistsError / OSError otherwise.
void prepareOut(const std::string& dir, bool force, const char* what) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    throwOSError(std::string(what) + " " + dir + ": exists and is not a folder");
  if (!force && fs::is_directory(dir, ec) && !fs::is_empty(dir, ec)) {
    const std::string msg = std::string(what) + " " + dir +
                            ": the folder exists and is not empty (force=True writes into it)";
    PyErr_SetString(PyExc_FileExistsError, msg.c_str());
    throw py::error_already_set();
  }
  fs::create_directories(dir, ec);
  if (ec) throwOSError(std::string(what) + " " + dir + ": " + ec.message());
}

/// Runs job(stop) on a worker thread while this thread, without the GIL, waits for it and checks
/// for Ctrl-C every 0.1 s (raising *stop). Python callbacks from the job take the GIL themselves.
/// Returns true when interrupted (the KeyboardInterrupt is then pending: raise it after writing).
bool runInterruptible(const std::function<void(const std::atomic<bool>*)>& job) {
  std::atomic<bool> stop{false};
  std::mutex mu;
  std::condition_variable cv;
  bool done = false;
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      try {
        job(&stop);
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mu);
      done = true;
      cv.notify_all();
    });
    std::unique_lock<std::mutex> lock(mu);
    while (!done) {
      if (cv.wait_for(lock, std::chrono::milliseconds(100), [&] { return done; })) break;
      lock.unlock();
      {
        py::gil_scoped_acquire gil;
        if (!interrupted && PyErr_CheckSignals() != 0) {
          interrupted = true;
          PyErr_Clear();
          stop = true;
        }
      }
      lock.lock();
    }
    lock.unlock();
    worker.join();
  }
  if (error) std::rethrow_exception(error);
  return interrupted;
}

[[noreturn]] void raiseInterrupt() {
  PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

/// A Python progress callback called from a worker: with the GIL; an exception it raises stops
/// the job and is raised afterwards.
struct Callback {
  py::object fn;
  std::exception_ptr error;
  std::mutex mu;
  template <class... A>
  void operator()(const std::atomic<bool>* stop, A&&... args) {
    if (fn.is_none()) return;
    std::lock_guard<std::mutex> lock(mu);
    if (error) return;
    py::gil_scoped_acquire gil;
    try {
      fn(std::forward<A>(args)...);
    } catch (...) {
      error = std::current_exception();
      const_cast<std::atomic<bool>*>(stop)->store(true);
    }
  }
  void rethrow() {
    if (error) std::rethrow_exception(error);
  }
};

Scene sceneFrom(const py::object& o, std::string* path) {
  if (o.is_none()) {
    *path = (fs::path(dataDir()) / "scenes" / "default.yaml").string();
  } else if (py::isinstance<Scene>(o)) {
    *path = "the scene";
    return o.cast<Scene>();
  } else {
    *path = pathOf(o);
  }
  std::string why;
  auto s = loadScene(*path, &why);
  if (!s) {
    if (o.is_none())
      why += " (the default scene: give scene=, or set NBV_DATA to nbv's data folder)";
    std::error_code ec;
    if (!fs::exists(*path, ec)) {
      PyErr_SetString(PyExc_FileNotFoundError, why.c_str());
      throw py::error_already_set();
    }
    throwValueError(why);
  }
  return *s;
}

StereoRig rigFrom(const py::object& o) {
  if (py::isinstance<StereoRig>(o)) return o.cast<StereoRig>();
  if (py::isinstance<RigFile>(o)) return o.cast<RigFile>().rig;
  const std::string p = pathOf(o);
  std::string why;
  const auto rf = loadRigFile(p, &why);
  if (!rf) throwValueError(why);
  return rf->rig;
}

/// "a,b" from a string or a list of strings / enums.
std::string listArg(const py::object& o) {
  if (py::isinstance<py::str>(o)) return o.cast<std::string>();
  std::string out;
  const py::object to_string = py::module_::import("nbv").attr("toString");
  for (const py::handle& h : o)
    out += (out.empty() ? "" : ",") +
           std::string(py::isinstance<py::str>(h) ? py::str(h) : py::str(to_string(h)));
  return out;
}

// --- results -------------------------------------------------------------------------------------

struct RunResult {
  RunStats stats;
  std::string out_dir;
  std::map<std::string, std::string> files;
  Fusion fusion = Fusion::Subpixel;
  std::map<int, TargetEstimate> estimates;                  ///< the driving fusion's
  std::map<Fusion, std::map<int, TargetEstimate>> fusions;  ///< every fusion computed
  std::map<int, TargetSet> sets;                            ///< the cells' sets
  std::map<int, Vec2> truth;
  double distance_m = 0, mean_error_m = 0;
  Pose2 last_pose;
};

struct StudyResult {
  std::vector<RenderedScene> scenes;
  std::vector<RenderedCurveSummary> curves;
  std::string out_dir;
  std::map<std::string, std::string> files;
  double wall_s = 0;
  bool stopped = false;
};

struct SimulateResult {
  std::vector<TrialResult> trials;
  std::vector<MethodCurve> curves;
  std::string out_dir;
  std::map<std::string, std::string> files;
  double wall_s = 0;
  bool stopped = false;
};

std::map<std::string, std::string> filesIn(const std::string& dir,
                                           const std::vector<std::string>& names) {
  std::map<std::string, std::string> files;
  for (const std::string& n : names) {
    const fs::path p = fs::path(dir) / n;
    std::error_code ec;
    if (fs::exists(p, ec)) files[fs::path(n).stem().string()] = p.string();
  }
  return files;
}

py::object loadJson(const std::string& path) {
  const py::object open = py::module_::import("builtins").attr("open");
  const py::object f = open(path, "r");
  const py::object data = py::module_::import("json").attr("load")(f);
  f.attr("close")();
  return data;
}

template <class V>
py::array_t<double> matrixOf(const std::vector<std::vector<V>>& rows) {
  const std::size_t cols = rows.empty() ? 0 : rows.front().size();
  py::array_t<double> a(std::vector<py::ssize_t>{static_cast<py::ssize_t>(rows.size()),
                                                 static_cast<py::ssize_t>(cols)});
  auto w = a.mutable_unchecked<2>();
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < cols; ++j)
      w(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) =
          j < rows[i].size() ? static_cast<double>(rows[i][j]) : std::nan("");
  return a;
}

py::array_t<double> posesOf(const std::vector<Pose2>& poses) {
  std::vector<std::vector<double>> rows;
  for (const Pose2& p : poses) rows.push_back({p.r.x(), p.r.y(), p.theta});
  if (rows.empty()) return py::array_t<double>(std::vector<py::ssize_t>{0, 3});
  return matrixOf(rows);
}

// --- the jobs ------------------------------------------------------------------------------------

RunResult run(const py::object& scene_arg, int steps, const py::object& out_arg,
              const py::object& rig_arg, const py::object& record_arg, bool render_whole,
              bool force, const py::object& progress_fn, py::dict kw) {
  const SessionKeywords k = takeSessionKeywords(&kw);
  refuseUnknown(kw, "run");
  if (out_arg.is_none()) throwValueError("out: give the output folder");
  std::string scene_path;
  Scene scene = sceneFrom(scene_arg, &scene_path);
  if (!rig_arg.is_none()) scene.rig = rigFrom(rig_arg);
  RunOptions opt;
  opt.steps = steps;
  opt.record_dir = record_arg.is_none() ? "" : pathOf(record_arg);
  opt.window_render = !render_whole;
  SessionOptions& s = opt.session;
  s = sessionOptions(k, "run", pathOf(out_arg));
  resolveTags(k, &scene.family, &scene.border_bits);
  opt.scene = scene;
  s.detector.family = scene.family;
  s.detector.border_bits = scene.border_bits;
  std::string why;
  if (!checkSteps(steps, &why)) throwValueError("steps: " + why);
  s.rig = scene.rig;
  if (!s.isValid(&why)) throwValueError(why);
  if (!checkFrameSize(s.rig, s.detector, &why)) throwValueError(scene_path + ": " + why);
  if (!checkStepInScene(scene, s.planner.step_m, &why))
    throwValueError("step_mm: " + why + " in " + scene_path);
  prepareOut(s.out_dir, force, "out");
  if (!opt.record_dir.empty()) prepareOut(opt.record_dir, force, "record");

  RunResult res;
  res.out_dir = s.out_dir;
  res.fusion = s.fusion;
  res.truth = sceneSession(scene, s).truth;
  // The results after the last frame (a stopped or failed run raises instead of returning).
  opt.on_frame = [&res, steps](int frame, const Pose2& pose, const Session& session) {
    if (frame + 1 < steps) return;
    res.estimates = session.estimates();
    res.fusions.clear();
    res.sets.clear();
    for (Fusion f : {Fusion::Kalman, Fusion::Cells, Fusion::Subpixel})
      if (const FusionMap* fm = session.fusion(f)) {
        res.fusions[f] = fm->estimates();
        if (f == Fusion::Cells)
          for (const auto& [id, e] : fm->estimates())
            if (auto set = fm->setOf(id)) res.sets[id] = *set;
      }
    res.distance_m = session.distance();
    res.mean_error_m = session.meanError();
    res.last_pose = pose;
  };
  Callback cb{progress_fn, nullptr, {}};
  bool ok = false;
  const bool interrupted = runInterruptible([&](const std::atomic<bool>* stop) {
    ok = runClosedLoop(
        opt, [&](const RunProgress& p) { cb(stop, p); }, stop, &res.stats, &why);
  });
  cb.rethrow();
  if (!ok) throwRuntimeError(why + " (outputs so far are in " + s.out_dir + ")");
  res.files = filesIn(s.out_dir, {"summary.json", "observations.csv", "trajectory.csv"});
  if (!opt.record_dir.empty()) res.files["record"] = opt.record_dir;
  if (interrupted) raiseInterrupt();
  return res;
}

StudyResult study(const py::object& out_arg, std::optional<int> scenes,
                  std::optional<int> first_scene, int steps, const py::object& methods,
                  const py::object& fusions, int targets, double tag_size,
                  const py::object& scene_files, int threads, bool force,
                  const py::object& progress_fn, py::dict kw) {
  const SessionKeywords k = takeSessionKeywords(&kw);
  refuseUnknown(kw, "study");
  if (out_arg.is_none()) throwValueError("out: give the output folder");
  const std::string out = pathOf(out_arg);
  RenderedStudyOptions st;
  if (scenes) st.scenes = *scenes;
  if (first_scene) st.first_scene = *first_scene;
  st.steps = steps;
  st.layout.n_targets = targets;
  st.layout.tag_size_m = finite(tag_size, "tag_size");
  st.threads = threads;
  std::string why;
  const auto ms = parseMethods(listArg(methods), &why);
  if (!ms) throwValueError("methods: " + why);
  st.methods = *ms;
  const auto fs_ = parseFusions(listArg(fusions), &why);
  if (!fs_) throwValueError("fusions: " + why);
  st.fusions = *fs_;
  if (!parsePixels(k.pixels))
    throwValueError("pixels: unknown '" + k.pixels + "' (known: integer, subpixel)");
  const fs::path scratch =
      fs::temp_directory_path() / ("nbv-python-study-" + std::to_string(::getpid()));
  bool noise_used = false;
  for (Fusion f : st.fusions) {  // as cmd_study's configureStudy
    SessionKeywords kf = k;
    kf.fusion = toString(f);
    if (f == Fusion::Subpixel) kf.pixels = toString(Pixels::Subpixel);
    if (kf.pixels != toString(Pixels::Subpixel)) kf.noise.clear();
    noise_used = noise_used || !kf.noise.empty();
    SessionOptions so = sessionOptions(kf, "study", scratch.string());
    so.rig = paperBaseScene().rig;
    st.sessions[f] = so;
  }
  if (!k.noise.empty() && !noise_used)
    throwValueError("noise " + k.noise +
                    ": used only by the subpixel fusion (give fusions with subpixel or "
                    "pixels='subpixel')");
  st.scratch_dir = scratch.string();
  const bool files_given = !scene_files.is_none();
  if (files_given) {
    for (const py::handle& h : scene_files) {
      const std::string p = pathOf(h);
      auto sc = loadScene(p, &why);
      if (!sc) throwValueError("scene_files: " + why);
      st.scene_list.push_back(std::move(*sc));
      st.scene_names.push_back(fs::path(p).filename().string());
    }
    // As cmd_study: the whole list unless a range is given.
    if (!first_scene) st.first_scene = 0;
    if (!scenes) st.scenes = static_cast<int>(st.scene_list.size()) - st.first_scene;
  }
  if (!st.isValid(&why)) throwValueError(why);
  prepareOut(out, force, "out");
  // Several loops side by side: llvmpipe rasterizes on the calling thread, as cmd_study sets it.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  if ((st.threads > 1 || (st.threads == 0 && cores > 1)) && !std::getenv("LP_NUM_THREADS"))
    ::setenv("LP_NUM_THREADS", "0", 0);
  StudyResult res;
  res.out_dir = out;
  Callback cb{progress_fn, nullptr, {}};
  bool ok = false;
  const auto t0 = Clock::now();
  const bool interrupted = runInterruptible([&](const std::atomic<bool>* stop) {
    ok = runRenderedStudy(
        st,
        [&](const RenderedProgress& p) { cb(stop, p.runs_done, p.runs, p.frames_done, p.frames); },
        stop, &res.scenes, &why);
  });
  std::error_code ec;
  fs::remove_all(scratch, ec);
  cb.rethrow();
  if (!ok) throwRuntimeError(why);
  res.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  res.stopped = static_cast<int>(res.scenes.size()) < st.scenes;
  if (res.scenes.empty()) {
    if (interrupted) raiseInterrupt();
    throwRuntimeError("no scene finished, nothing written");
  }
  st.scenes = static_cast<int>(res.scenes.size());
  nlohmann::json params = st.parameters();
  params["first_scene"] = st.first_scene;
  params["scenes"] = st.scenes;
  bool written = false;
  {
    py::gil_scoped_release release;
    written = writeRenderedStudy(out, params, res.scenes, res.wall_s, &why, res.stopped);
    if (written) res.curves = summarizeRenderedStudy(params, res.scenes);
  }
  if (!written) throwOSError(why);
  res.files =
      filesIn(out, {"summary.json", "error_vs_frames.csv", "error_vs_distance.csv", "per_scene.csv",
                    "timing.json", "fig_error_vs_frames.png", "fig_error_vs_distance.png"});
  if (interrupted) raiseInterrupt();
  return res;
}

SimulateResult simulate(const py::object& out_arg, int trials, int first_trial, int iterations,
                        std::uint64_t seed, const py::object& methods, const py::object& fusions,
                        double cell_margin_px, int targets, double step_mm, double sigma_px,
                        std::optional<double> rho, const std::string& oracle_objective, int threads,
                        const py::object& rig_arg, int width, int height, double fov_deg,
                        double baseline_m, const std::string& flow, const std::string& prediction,
                        bool force, const py::object& progress_fn) {
  StudyOptions so;
  so.trials = trials;
  so.first_trial = first_trial;
  so.iterations = iterations;
  so.seed = seed;
  so.targets = targets;
  so.threads = threads;
  so.cells.margin_px = finite(cell_margin_px, "cell_margin_px");
  std::string why;
  // As cmd_simulate's configureStudy.
  const auto ms = parseMethods(listArg(methods), &why);
  if (!ms) throwValueError("methods: " + why);
  so.methods = *ms;
  const auto fu = parseFusions(listArg(fusions), &why);
  if (!fu) throwValueError("fusions: " + why);
  for (Fusion f : *fu)
    if (f == Fusion::Subpixel)
      throwValueError(
          "fusions: subpixel needs detected columns (nbv.run or replay, pixels='subpixel'); the "
          "point simulator's columns are exact projections");
  so.fusions = *fu;
  const auto fm = parseFlowMode(flow);
  if (!fm) throwValueError("flow: unknown '" + flow + "' (known: constant, paper)");
  const auto pr = parsePrediction(prediction);
  if (!pr) throwValueError("prediction: unknown '" + prediction + "' (known: fusion, paper)");
  so.planner.flow_mode = *fm;
  so.planner.prediction = *pr;
  if (rho) so.planner.flow.rho = finite(*rho, "rho");
  for (Fusion f : so.fusions) so.rho_by_fusion[f] = rho ? *rho : defaultRho(f);
  StereoRig rig;
  if (!rig_arg.is_none()) {
    rig = rigFrom(rig_arg);
  } else {  // RigArgs::resolve: the paper's rig adjusted by width, height, fov and baseline
    rig.image_width = width;
    rig.image_height = height;
    rig.focal_px = 0.5 * width / std::tan(0.5 * finite(fov_deg, "fov_deg") * kPi / 180.0);
    rig.cx = 0.5 * width;
    rig.cy = 0.5 * height;
    rig.baseline_m = finite(baseline_m, "baseline_m");
    if (!checkPlausibleRig(rig, &why)) throwValueError(why);
  }
  so.planner.rig = rig;
  so.planner.step_m = finite(step_mm, "step_mm") * 1e-3;
  so.planner.noise = PixelNoise{finite(sigma_px, "sigma_px"), sigma_px};
  const auto oo = parseObjective(oracle_objective);
  if (!oo)
    throwValueError("oracle_objective must be supremum or centroid, got '" + oracle_objective +
                    "'");
  so.planner.oracle_objective = *oo;
  if (!so.isValid(&why)) throwValueError(why);
  if (!(sigma_px > 0.0)) throwValueError("sigma_px must be positive");
  const std::string out = out_arg.is_none() ? "" : pathOf(out_arg);
  if (!out.empty()) prepareOut(out, force, "out");
  SimulateResult res;
  res.out_dir = out;
  Callback cb{progress_fn, nullptr, {}};
  const auto t0 = Clock::now();
  const bool interrupted = runInterruptible([&](const std::atomic<bool>* stop) {
    res.trials = runStudy(
        so, [&](int done, int total) { cb(stop, done, total); }, stop);
  });
  cb.rethrow();
  res.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  res.stopped = static_cast<int>(res.trials.size()) < so.trials;
  if (res.trials.empty()) {
    if (interrupted) raiseInterrupt();
    throwRuntimeError("no trial finished");
  }
  so.trials = static_cast<int>(res.trials.size());
  bool written = true;
  {
    py::gil_scoped_release release;
    if (!out.empty()) written = writeStudy(out, so, res.trials, res.wall_s, &why, res.stopped);
    if (written) res.curves = aggregate(res.trials, so);
  }
  if (!written) throwOSError(why);
  if (!out.empty())
    res.files =
        filesIn(out, {"summary.json", "error_vs_distance.csv", "estimates.csv", "trajectories.csv",
                      "snapshots.csv", "snapshot_sets.csv", "fig3_trajectories.png",
                      "fig4_error_vs_distance.png", "fig5_ellipses.png"});
  if (interrupted) raiseInterrupt();
  return res;
}

}  // namespace

void bindRuns(py::module_& m) {
  m.def("dataDir", &dataDir, "nbv's data folder (scenes): $NBV_DATA, else beside the module.");

  py::class_<RunProgress>(m, "RunProgress")
      .def_readonly("frame", &RunProgress::frame)
      .def_readonly("frames", &RunProgress::frames)
      .def_readonly("distance_m", &RunProgress::distance_m)
      .def_readonly("mean_trace", &RunProgress::mean_trace)
      .def_readonly("fps", &RunProgress::fps)
      .def_readonly("mean_error_m", &RunProgress::mean_error_m);

  py::class_<RunResult>(m, "RunResult", "What nbv.run computed (RunStats and the final estimates).")
      .def_property_readonly("frames", [](const RunResult& r) { return r.stats.frames; })
      .def_property_readonly("wall_s", [](const RunResult& r) { return r.stats.wall_s; })
      .def_property_readonly("fps", [](const RunResult& r) { return r.stats.fps(); })
      .def_property_readonly("sense_wall_s",
                             [](const RunResult& r) { return r.stats.sense_wall_s; })
      .def_property_readonly("render_cpu_s",
                             [](const RunResult& r) { return r.stats.render_cpu_s; })
      .def_property_readonly("detect_cpu_s",
                             [](const RunResult& r) { return r.stats.detect_cpu_s; })
      .def_property_readonly("full_renders",
                             [](const RunResult& r) { return r.stats.full_renders; })
      .def_property_readonly("window_renders",
                             [](const RunResult& r) { return r.stats.window_renders; })
      .def_property_readonly("stopped", [](const RunResult& r) { return r.stats.stopped; })
      .def_property_readonly("frames_with_detections",
                             [](const RunResult& r) { return r.stats.frames_with_detections; })
      .def_property_readonly("targets_localized",
                             [](const RunResult& r) { return r.stats.targets_localized; })
      .def_property_readonly("rejections", [](const RunResult& r) { return r.stats.rejections; })
      .def_readonly("fusion", &RunResult::fusion, "the driving fusion")
      .def_readonly("estimates", &RunResult::estimates, "{id: TargetEstimate}, driving fusion")
      .def_readonly("fusions", &RunResult::fusions, "{Fusion: {id: TargetEstimate}}")
      .def_readonly("sets", &RunResult::sets, "{id: TargetSet} of the cells")
      .def_readonly("truth", &RunResult::truth)
      .def_readonly("distance_m", &RunResult::distance_m)
      .def_readonly("mean_error_m", &RunResult::mean_error_m)
      .def_readonly("last_pose", &RunResult::last_pose)
      .def_readonly("out_dir", &RunResult::out_dir)
      .def_readonly("files", &RunResult::files, "{'summary': path, 'observations': ..., ...}")
      .def_property_readonly(
          "summary", [](const RunResult& r) { return loadJson(r.files.at("summary")); },
          "summary.json as a dict");
  m.def(
      "run",
      [](const py::object& scene, int steps, const py::object& out, const py::object& rig,
         const py::object& record, bool render_whole, bool force, const py::object& progress,
         py::kwargs kwargs) {
        return run(scene, steps, out, rig, record, render_whole, force, progress, py::dict(kwargs));
      },
      "scene"_a = py::none(), "steps"_a = 1500, "out"_a = py::none(), "rig"_a = py::none(),
      "record"_a = py::none(), "render_whole"_a = false, "force"_a = false,
      "progress"_a = py::none(),
      "`nbv run`: the closed loop on a rendered scene (a path or a Scene; default "
      "data/scenes/default.yaml), writing summary.json, observations.csv and trajectory.csv "
      "into out. Keywords as run's options: method, fusion, pixels, noise, cell_margin_px, "
      "step_mm, sigma_px, rho, flow, prediction, decimate, detector_threads, full_frame, "
      "no_fit_edges, family, border_bits, dump_frames. progress(RunProgress) every 0.5 s.");

  py::class_<ErrorStats>(m, "ErrorStats")
      .def_readonly("targets", &ErrorStats::targets)
      .def_readonly("scenes", &ErrorStats::scenes)
      .def_readonly("mean", &ErrorStats::mean)
      .def_readonly("median", &ErrorStats::median)
      .def_readonly("q1", &ErrorStats::q1)
      .def_readonly("q3", &ErrorStats::q3)
      .def_readonly("mean_nees", &ErrorStats::mean_nees)
      .def_readonly("frac_inside", &ErrorStats::frac_inside);
  py::class_<RenderedCurveSummary>(m, "RenderedCurveSummary")
      .def_readonly("method", &RenderedCurveSummary::method)
      .def_readonly("fusion", &RenderedCurveSummary::fusion)
      .def_readonly("at_frames", &RenderedCurveSummary::at_frames)
      .def_readonly("at_distance", &RenderedCurveSummary::at_distance)
      .def_readonly("mean_distance_m", &RenderedCurveSummary::mean_distance_m);
  py::class_<RenderedRun>(m, "RenderedRun", "One method driven by one fusion on one scene.")
      .def_readonly("method", &RenderedRun::method)
      .def_readonly("fusion", &RenderedRun::fusion)
      .def_readonly("baseline_step_m", &RenderedRun::baseline_step_m)
      .def_readonly("frames_with_detections", &RenderedRun::frames_with_detections)
      .def_property_readonly(
          "poses", [](const RenderedRun& r) { return posesOf(r.poses); },
          "(frames, 3): x, y, theta")
      .def_property_readonly("distance_m",
                             [](const RenderedRun& r) {
                               return py::array_t<double>(
                                   static_cast<py::ssize_t>(r.distance_m.size()),
                                   r.distance_m.data());
                             })
      .def_property_readonly(
          "error_m", [](const RenderedRun& r) { return matrixOf(r.error_m); },
          "(frames, tags), NaN without an estimate")
      .def_property_readonly("nees", [](const RenderedRun& r) { return matrixOf(r.nees); })
      .def_readonly("seconds", &RenderedRun::seconds);
  py::class_<RenderedScene>(m, "RenderedScene")
      .def_readonly("scene", &RenderedScene::scene)
      .def_readonly("tags", &RenderedScene::tags)
      .def_readonly("runs", &RenderedScene::runs);
  py::class_<StudyResult>(m, "StudyResult")
      .def_readonly("scenes", &StudyResult::scenes)
      .def_readonly("curves", &StudyResult::curves)
      .def_readonly("out_dir", &StudyResult::out_dir)
      .def_readonly("files", &StudyResult::files)
      .def_readonly("wall_s", &StudyResult::wall_s)
      .def_readonly("stopped", &StudyResult::stopped)
      .def_property_readonly("summary",
                             [](const StudyResult& r) { return loadJson(r.files.at("summary")); });
  m.def(
      "study",
      [](const py::object& out, std::optional<int> scenes, std::optional<int> first_scene,
         int steps, const py::object& methods, const py::object& fusions, int targets,
         double tag_size, const py::object& scene_files, int threads, bool force,
         const py::object& progress, py::kwargs kwargs) {
        return study(out, scenes, first_scene, steps, methods, fusions, targets, tag_size,
                     scene_files, threads, force, progress, py::dict(kwargs));
      },
      "out"_a = py::none(), "scenes"_a = py::none(), "first_scene"_a = py::none(), "steps"_a = 1500,
      "methods"_a = "supremum,centroid,circle,straight", "fusions"_a = "kalman,cells,subpixel",
      "targets"_a = 4, "tag_size"_a = 0.2, "scene_files"_a = py::none(), "threads"_a = 0,
      "force"_a = false, "progress"_a = py::none(),
      "`nbv study`: the rendered study, its files in out: scenes (default 10) random layouts from "
      "first_scene (default 1), or the scene_files (default: all of them). Session keywords as "
      "nbv.run's; "
      "progress(runs_done, runs, frames_done, frames).");

  py::class_<CheckpointEstimates>(m, "CheckpointEstimates")
      .def_readonly("label", &CheckpointEstimates::label)
      .def_readonly("distance_m", &CheckpointEstimates::distance_m)
      .def_readonly("targets", &CheckpointEstimates::targets)
      .def_readonly("area_m2", &CheckpointEstimates::area_m2)
      .def_readonly("contains_truth", &CheckpointEstimates::contains_truth);
  py::class_<MethodTrial>(m, "MethodTrial", "One method with one fusion in one trial.")
      .def_readonly("method", &MethodTrial::method)
      .def_readonly("fusion", &MethodTrial::fusion)
      .def_readonly("checkpoints", &MethodTrial::checkpoints)
      .def_readonly("empty_recoveries", &MethodTrial::empty_recoveries)
      .def_property_readonly("error_on_grid",
                             [](const MethodTrial& t) {
                               return py::array_t<double>(
                                   static_cast<py::ssize_t>(t.error_on_grid.size()),
                                   t.error_on_grid.data());
                             })
      .def_readonly("distance_m", &MethodTrial::distance_m)
      .def_readonly("final_error_m", &MethodTrial::final_error_m)
      .def_readonly("out_of_view", &MethodTrial::out_of_view)
      .def_readonly("min_g", &MethodTrial::min_g)
      .def_readonly("max_step_m", &MethodTrial::max_step_m)
      .def_readonly("seconds", &MethodTrial::seconds)
      .def_property_readonly("trajectory",
                             [](const MethodTrial& t) { return posesOf(t.trajectory); });
  py::class_<TrialResult>(m, "TrialResult")
      .def_readonly("trial", &TrialResult::trial)
      .def_property_readonly("targets",
                             [](const TrialResult& t) {
                               std::vector<std::vector<double>> rows;
                               for (const Vec2& v : t.targets) rows.push_back({v.x(), v.y()});
                               return matrixOf(rows);
                             })
      .def_readonly("methods", &TrialResult::methods);
  py::class_<CheckpointStats>(m, "CheckpointStats")
      .def_readonly("label", &CheckpointStats::label)
      .def_readonly("targets", &CheckpointStats::targets)
      .def_readonly("mean_error_m", &CheckpointStats::mean_error_m)
      .def_readonly("mean_nees", &CheckpointStats::mean_nees)
      .def_readonly("frac_nees_above", &CheckpointStats::frac_nees_above)
      .def_readonly("frac_contains", &CheckpointStats::frac_contains)
      .def_readonly("mean_area_m2", &CheckpointStats::mean_area_m2)
      .def_readonly("mean_sqrt_trace_m", &CheckpointStats::mean_sqrt_trace_m);
  py::class_<MethodCurve>(m, "MethodCurve")
      .def_readonly("method", &MethodCurve::method)
      .def_readonly("fusion", &MethodCurve::fusion)
      .def_readonly("checkpoints", &MethodCurve::checkpoints)
      .def_property_readonly("mean_error",
                             [](const MethodCurve& c) {
                               return py::array_t<double>(
                                   static_cast<py::ssize_t>(c.mean_error.size()),
                                   c.mean_error.data());
                             })
      .def_readonly("trials", &MethodCurve::trials)
      .def_readonly("mean_distance_m", &MethodCurve::mean_distance_m)
      .def_readonly("mean_final_error_m", &MethodCurve::mean_final_error_m)
      .def_readonly("seconds", &MethodCurve::seconds)
      .def("errorAt", &MethodCurve::errorAt, "distance_m"_a, "grid_m"_a = 1e-3);
  py::class_<SimulateResult>(m, "SimulateResult")
      .def_readonly("trials", &SimulateResult::trials)
      .def_readonly("curves", &SimulateResult::curves)
      .def_readonly("out_dir", &SimulateResult::out_dir)
      .def_readonly("files", &SimulateResult::files)
      .def_readonly("wall_s", &SimulateResult::wall_s)
      .def_readonly("stopped", &SimulateResult::stopped)
      .def_property_readonly("summary", [](const SimulateResult& r) -> py::object {
        if (!r.files.count("summary")) return py::none();
        return loadJson(r.files.at("summary"));
      });
  m.def("simulate", &simulate, "out"_a = py::none(), "trials"_a = 100, "first_trial"_a = 0,
        "iterations"_a = 10000, "seed"_a = 1, "methods"_a = "supremum,centroid,circle,straight",
        "fusions"_a = "kalman,cells", "cell_margin_px"_a = 0.0, "targets"_a = 4, "step_mm"_a = 0.1,
        "sigma_px"_a = 0.25, "rho"_a = py::none(), "oracle_objective"_a = "supremum",
        "threads"_a = 0, "rig"_a = py::none(), "width"_a = 1024, "height"_a = 768,
        "fov_deg"_a = 70.0, "baseline_m"_a = 0.05, "flow"_a = "paper", "prediction"_a = "fusion",
        "force"_a = false, "progress"_a = py::none(),
        "`nbv simulate`: the paper's Monte-Carlo study on point targets; its files in out when "
        "given. progress(done, total).");
}

}  // namespace nbv::python
