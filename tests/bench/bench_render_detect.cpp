// The closed loop's cost per stage and per resolution (640x480, 1024x768, 1920x1080) on the default
// scene, scaled to each resolution at the same 70 deg horizontal field of view:
//   Render/<h>, RenderWindows/<h>   one eye, whole image / the tag tracker's windows only
//   Detect/<h>, DetectWindows/<h>   AprilTag on the whole image / in the tracker's windows
//   Floor/<h>                       one whole render + one whole detection of one image: the
//                                   bare cost the loop is measured against (lib/doc/performance.md)
//   Loop/<h>/windows:0|1            runClosedLoop (both eyes, fusion, planning, outputs) with
//                                   whole frames / windowed rendering: counter fps
//   RenderStereoPair/parallel:0|1, DetectRawLibrary: the renderer's threading and the wrapper's
//                                   overhead over the AprilTag C library
// Time is wall clock, CPU the process's CPU time (every thread: llvmpipe's rasterizer threads
// too). On a shared machine compare figures of one run, and prefer CPU. NBV_BENCH_FRAMES sets the
// loop's frames (default 300). LP_NUM_THREADS sets llvmpipe's rasterizer threads (one pool per
// process, shared by every context).
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <stdexcept>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/edge_fit.hpp"
#include "nbv/detect/tag_tracker.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv/render/camera_renderer.hpp"

using namespace nbv;

namespace {

const Scene& defaultScene() {
  static const Scene s = [] {
    std::string why;
    auto out = loadScene(std::string(NBV_DATA_DIR) + "/scenes/default.yaml", &why);
    if (!out) throw std::runtime_error(why);
    return *out;
  }();
  return s;
}

/// The default scene with its rig at height h of {480, 768, 1080} (width 640, 1024, 1920), the
/// principal point at the centre and the default's horizontal field of view.
Scene sceneAt(int h) {
  Scene s = defaultScene();
  const int w = h == 480 ? 640 : h == 768 ? 1024 : 1920;
  s.rig.focal_px = s.rig.focal_px * w / s.rig.image_width;
  s.rig.image_width = w;
  s.rig.image_height = h;
  s.rig.cx = 0.5 * w;
  s.rig.cy = 0.5 * h;
  return s;
}

std::unique_ptr<CameraRenderer> renderer(const Scene& s) {
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  if (!r) throw std::runtime_error(why);
  return r;
}

std::unique_ptr<AprilTagDetector> detector() {
  std::string why;
  auto d = AprilTagDetector::create(DetectorOptions{}, &why);
  if (!d) throw std::runtime_error(why);
  return d;
}

/// The left image at the start pose, and the windows a tracker reads after detecting on it.
struct StartFrame {
  cv::Mat image;
  std::vector<cv::Rect> windows;
};
StartFrame startFrame(const Scene& s, CameraRenderer& r, const AprilTagDetector& d) {
  StartFrame f;
  std::string why;
  if (!r.render(s.start, Eye::Left, &f.image, &why)) throw std::runtime_error(why);
  TrackerOptions o;
  TagTracker t(d, o);
  t.detect(f.image);
  f.windows = t.nextWindows(f.image.size());
  if (f.windows.empty()) throw std::runtime_error("no tag tracked at the start pose");
  return f;
}

void setPixels(benchmark::State& state, const std::vector<cv::Rect>& windows) {
  double area = 0;
  for (const cv::Rect& w : windows) area += w.area();
  state.counters["window_px"] = area;
}

void BM_Render(benchmark::State& state) {
  const Scene s = sceneAt(static_cast<int>(state.range(0)));
  auto r = renderer(s);
  std::string why;
  cv::Mat img;
  Pose2 p = s.start;
  for (auto _ : state) {
    p.theta += 1e-4;  // a new pose each frame, as in the closed loop
    if (!r->render(p, Eye::Left, &img, &why)) return state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(img.data);
  }
}

void BM_RenderWindows(benchmark::State& state) {
  const Scene s = sceneAt(static_cast<int>(state.range(0)));
  auto r = renderer(s);
  auto d = detector();
  const StartFrame f = startFrame(s, *r, *d);
  std::string why;
  cv::Mat img;
  Pose2 p = s.start;
  for (auto _ : state) {
    p.theta += 1e-4;
    if (!r->renderWindows(p, Eye::Left, f.windows, &img, &why))
      return state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(img.data);
  }
  setPixels(state, f.windows);
}

void BM_Detect(benchmark::State& state) {
  const Scene s = sceneAt(static_cast<int>(state.range(0)));
  auto r = renderer(s);
  auto d = detector();
  const StartFrame f = startFrame(s, *r, *d);
  for (auto _ : state) {
    auto dets = d->detect(f.image);
    if (dets.empty()) return state.SkipWithError("no tag detected");
    benchmark::DoNotOptimize(dets.data());
  }
}

void BM_DetectWindows(benchmark::State& state) {
  const Scene s = sceneAt(static_cast<int>(state.range(0)));
  auto r = renderer(s);
  auto d = detector();
  const StartFrame f = startFrame(s, *r, *d);
  TrackerOptions o;
  o.full_every = 1 << 30;  // windows every time
  TagTracker t(*d, o);
  t.detect(f.image);
  for (auto _ : state) {
    auto dets = t.detectInWindows(f.image);
    if (!dets || dets->empty()) return state.SkipWithError("lost the tags");
    benchmark::DoNotOptimize(dets->data());
  }
  setPixels(state, f.windows);
}

/// fitTagEdges alone (edge_fit.hpp) on every tag the library finds in the start image: counter
/// `tags` per iteration, so time / tags is the cost per tag.
void BM_FitTagEdges(benchmark::State& state) {
  const Scene s = sceneAt(static_cast<int>(state.range(0)));
  auto r = renderer(s);
  DetectorOptions o;
  o.fit_edges = false;
  std::string why;
  auto d = AprilTagDetector::create(o, &why);
  if (!d) return state.SkipWithError(why.c_str());
  const StartFrame f = startFrame(s, *r, *d);
  cv::Mat gray = f.image;
  if (gray.channels() == 3) cv::cvtColor(f.image, gray, cv::COLOR_BGR2GRAY);
  const auto dets = d->detect(gray);
  if (dets.empty()) return state.SkipWithError("no tag detected");
  for (auto _ : state) {
    for (const auto& t : dets) {
      auto corners = t.corners;
      cv::Point2d c;
      benchmark::DoNotOptimize(fitTagEdges(gray, 8.0, &corners, &c));
    }
  }
  state.counters["tags"] = static_cast<double>(dets.size());
}

void BM_Floor(benchmark::State& state) {
  const Scene s = sceneAt(static_cast<int>(state.range(0)));
  auto r = renderer(s);
  auto d = detector();
  std::string why;
  cv::Mat img;
  Pose2 p = s.start;
  for (auto _ : state) {
    p.theta += 1e-4;
    if (!r->render(p, Eye::Left, &img, &why)) return state.SkipWithError(why.c_str());
    auto dets = d->detect(img);
    benchmark::DoNotOptimize(dets.data());
  }
}

int loopFrames() {
  const char* env = std::getenv("NBV_BENCH_FRAMES");
  const int n = env ? std::atoi(env) : 300;
  return n > 0 ? n : 300;
}

/// The process's CPU time (every thread), seconds.
double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void BM_Loop(benchmark::State& state) {
  RunOptions opt;
  opt.scene = sceneAt(static_cast<int>(state.range(0)));
  opt.window_render = state.range(1) != 0;
  opt.steps = loopFrames();
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ("nbv_bench_loop_" + std::to_string(::getpid()));
  opt.session.out_dir = out.string();
  RunStats st;
  double frames = 0, render = 0, detect = 0, sense = 0, wall = 0, cpu = 0;
  for (auto _ : state) {
    std::string why;
    const double cpu0 = processCpuSeconds();
    if (!runClosedLoop(opt, nullptr, nullptr, &st, &why)) return state.SkipWithError(why.c_str());
    cpu += processCpuSeconds() - cpu0;
    frames += st.frames;
    wall += st.wall_s;
    render += st.render_cpu_s;
    detect += st.detect_cpu_s;
    sense += st.sense_wall_s;
  }
  std::filesystem::remove_all(out);
  state.counters["fps"] = frames / wall;
  state.counters["ms_per_frame"] = 1e3 * wall / frames;
  state.counters["cpu_ms_per_frame"] = 1e3 * cpu / frames;
  // Per image (each eye on its thread): the eyes' render and detect wall time.
  state.counters["render_ms_per_image"] = 1e3 * render / (2 * frames);
  state.counters["detect_ms_per_image"] = 1e3 * detect / (2 * frames);
  state.counters["sense_ms_per_frame"] = 1e3 * sense / frames;
}

void BM_RenderStereoPair(benchmark::State& state) {
  std::string why;
  auto r = StereoRenderer::create(defaultScene(), state.range(0) != 0, &why);
  if (!r) return state.SkipWithError(why.c_str());
  cv::Mat l, rr;
  Pose2 p = defaultScene().start;
  for (auto _ : state) {
    p.theta += 1e-4;
    if (!r->render(p, &l, &rr, &why)) return state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(l.data);
  }
  state.SetItemsProcessed(2 * state.iterations());  // images
}

// The C library called directly with the same parameters. With quad_sigma != 0 at decimate 1
// it blurs its input in place, so every call needs a fresh copy of the image (which the
// wrapper makes too); the copy is part of the cost of calling it correctly.
void BM_DetectRawLibrary(benchmark::State& state) {
  const DetectorOptions o;
  apriltag_family_t* fam = tag36h11_create();
  apriltag_detector_t* td = apriltag_detector_create();
  apriltag_detector_add_family_bits(td, fam, o.max_hamming);
  td->quad_decimate = static_cast<float>(o.decimate);
  td->quad_sigma = static_cast<float>(o.blur_sigma);
  td->nthreads = o.threads;
  td->refine_edges = o.refine_edges;
  td->decode_sharpening = o.sharpening;
  const Scene s = sceneAt(768);
  auto r = renderer(s);
  auto d = detector();
  const cv::Mat img = startFrame(s, *r, *d).image;
  cv::Mat copy(img.size(), CV_8UC1);
  image_u8_t im{copy.cols, copy.rows, static_cast<int32_t>(copy.step[0]), copy.ptr<uint8_t>(0)};
  for (auto _ : state) {
    img.copyTo(copy);
    zarray_t* dets = apriltag_detector_detect(td, &im);
    if (zarray_size(dets) != 4) state.SkipWithError("expected 4 tags");
    apriltag_detections_destroy(dets);
  }
  apriltag_detector_destroy(td);
  tag36h11_destroy(fam);
}

void resolutions(benchmark::internal::Benchmark* b) {
  b->ArgName("h")->Arg(480)->Arg(768)->Arg(1080);
}

}  // namespace

BENCHMARK(BM_Render)
    ->Apply(resolutions)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_RenderWindows)
    ->Apply(resolutions)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_Detect)
    ->Apply(resolutions)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_DetectWindows)
    ->Apply(resolutions)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_FitTagEdges)
    ->Apply(resolutions)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_Floor)
    ->Apply(resolutions)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_Loop)
    ->ArgNames({"h", "windows"})
    ->ArgsProduct({{480, 768, 1080}, {0, 1}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_RenderStereoPair)
    ->ArgName("parallel")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();
BENCHMARK(BM_DetectRawLibrary)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->MeasureProcessCPUTime();

int main(int argc, char** argv) {
  keepDetectorBuffersInTheHeap();  // as nbv does
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
