// Render and front-end cost at 1024x768 (the paper's rig) on the default scene.
//   bench_render_detect                     llvmpipe with its default thread count
//   LP_NUM_THREADS=1 bench_render_detect    one rasterizer thread per context
// Targets: rendering under 5 ms per image; the wrapper's detection within 10 % of
// calling the AprilTag C library directly on the same image.
#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>
#include <benchmark/benchmark.h>

#include <stdexcept>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/render/camera_renderer.hpp"

using namespace nbv;

namespace {

const Scene& scene() {
  static const Scene s = [] {
    std::string why;
    auto out = loadScene(std::string(NBV_DATA_DIR) + "/scenes/default.yaml", &why);
    if (!out) throw std::runtime_error(why);
    return *out;
  }();
  return s;
}

const cv::Mat& leftImage() {
  static const cv::Mat img = [] {
    std::string why;
    auto r = CameraRenderer::create(scene(), &why);
    if (!r) throw std::runtime_error(why);
    cv::Mat out;
    if (!r->render(scene().start, Eye::Left, &out, &why)) throw std::runtime_error(why);
    return out;
  }();
  return img;
}

void BM_RenderOneEye(benchmark::State& state) {
  std::string why;
  auto r = CameraRenderer::create(scene(), &why);
  if (!r) return state.SkipWithError(why.c_str());
  cv::Mat img;
  Pose2 p = scene().start;
  for (auto _ : state) {
    p.theta += 1e-4;  // a new pose each frame, as in the closed loop
    if (!r->render(p, Eye::Left, &img, &why)) return state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(img.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderOneEye)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderStereoPair(benchmark::State& state) {
  std::string why;
  auto r = StereoRenderer::create(scene(), state.range(0) != 0, &why);
  if (!r) return state.SkipWithError(why.c_str());
  cv::Mat l, rr;
  Pose2 p = scene().start;
  for (auto _ : state) {
    p.theta += 1e-4;
    if (!r->render(p, &l, &rr, &why)) return state.SkipWithError(why.c_str());
    benchmark::DoNotOptimize(l.data);
  }
  state.SetItemsProcessed(2 * state.iterations());  // images
}
BENCHMARK(BM_RenderStereoPair)
    ->ArgName("parallel")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

void BM_DetectWrapper(benchmark::State& state) {
  std::string why;
  auto d = AprilTagDetector::create(DetectorOptions{}, &why);
  if (!d) return state.SkipWithError(why.c_str());
  const cv::Mat& img = leftImage();
  for (auto _ : state) {
    auto dets = d->detect(img);
    if (dets.size() != 4) return state.SkipWithError("expected 4 tags");
    benchmark::DoNotOptimize(dets.data());
  }
}
BENCHMARK(BM_DetectWrapper)->Unit(benchmark::kMillisecond)->UseRealTime();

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
  const cv::Mat& img = leftImage();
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
BENCHMARK(BM_DetectRawLibrary)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole front end for one rendered pair: detection in both images and association.
void BM_FrontEndStereoPair(benchmark::State& state) {
  std::string why;
  auto d = AprilTagDetector::create(DetectorOptions{}, &why);
  auto r = StereoRenderer::create(scene(), false, &why);
  if (!d || !r) return state.SkipWithError(why.c_str());
  cv::Mat l, rr;
  if (!r->render(scene().start, &l, &rr, &why)) return state.SkipWithError(why.c_str());
  std::vector<int> ids = {0, 1, 2, 3};
  for (auto _ : state) {
    auto res = measureStereoPair(*d, l, rr, scene().rig, PixelNoise{}, scene().start, &ids);
    if (res.measurements.size() != 4) return state.SkipWithError("expected 4 measurements");
    benchmark::DoNotOptimize(res.measurements.data());
  }
}
BENCHMARK(BM_FrontEndStereoPair)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
