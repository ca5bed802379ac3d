// Windowed rendering (lib/doc/performance.md): the pixels of a window are the whole render's, bit
// for bit, so a tracker fed windows only detects what it detects on whole images.
#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_tracker.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;

namespace {

Scene defaultScene() {
  std::string why;
  auto s = loadScene(nbv::test::defaultScenePath(), &why);
  EXPECT_TRUE(s.has_value()) << why;
  return s ? *s : Scene{};
}

/// Pixels outside every window.
cv::Mat outsideMask(cv::Size size, const std::vector<cv::Rect>& windows) {
  cv::Mat mask(size, CV_8UC1, cv::Scalar(255));
  for (const cv::Rect& w : windows) mask(w & cv::Rect(cv::Point(0, 0), size)).setTo(0);
  return mask;
}

bool sameDetections(const std::vector<TagDetection>& a, const std::vector<TagDetection>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].id != b[i].id || a[i].centre != b[i].centre || a[i].corners != b[i].corners ||
        a[i].decision_margin != b[i].decision_margin)
      return false;
  return true;
}

}  // namespace

// Windows of odd sizes and places (overlapping, at the image's edges, partly outside it, on tags
// and on the ground) in both eyes at poses away from the start: inside, every pixel equals the
// whole render's; outside, 0.
TEST(WindowRender, WindowPixelsEqualTheWholeRender) {
  const Scene s = defaultScene();
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  ASSERT_TRUE(r) << why;
  const std::vector<cv::Rect> windows = {{100, 200, 161, 97}, {230, 250, 90, 90},
                                         {0, 0, 37, 51},      {990, 700, 100, 100},
                                         {-20, 380, 64, 33},  {497, 301, 3, 2}};
  const cv::Size size(s.rig.image_width, s.rig.image_height);
  for (double turn : {0.0, 0.013, -0.21}) {
    Pose2 p = s.start;
    p.theta += turn;
    p.r += Vec2(0.01, -0.02) * turn;
    for (Eye eye : {Eye::Left, Eye::Right}) {
      cv::Mat whole, part;
      ASSERT_TRUE(r->render(p, eye, &whole, &why)) << why;
      ASSERT_TRUE(r->renderWindows(p, eye, windows, &part, &why)) << why;
      ASSERT_EQ(part.size(), size);
      ASSERT_EQ(part.type(), CV_8UC1);
      for (const cv::Rect& w : windows) {
        const cv::Rect c = w & cv::Rect(cv::Point(0, 0), size);
        EXPECT_EQ(cv::norm(whole(c), part(c), cv::NORM_INF), 0.0)
            << "window " << c << " turn " << turn;
      }
      EXPECT_EQ(cv::countNonZero(part & outsideMask(size, windows)), 0);
      EXPECT_GT(cv::norm(whole, part, cv::NORM_INF), 0.0);  // the rest was not rendered
    }
  }
  cv::Mat none;
  ASSERT_TRUE(r->renderWindows(s.start, Eye::Left, {}, &none, &why)) << why;
  EXPECT_EQ(cv::countNonZero(none), 0);
}

// The loop's protocol on rendered frames: render the tracker's next windows, detect in them, and
// when a window loses its tag render the whole image and detect on it. Along a path that turns
// slowly, jumps (a tag is lost) and comes back, it gives the same detections, bit for bit, as the
// tracker on whole images, and it did use windows and fall back.
TEST(WindowRender, TrackerOnWindowsDetectsWhatItDetectsOnWholeImages) {
  const Scene s = defaultScene();
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  ASSERT_TRUE(r) << why;
  auto d_whole = AprilTagDetector::create(DetectorOptions{}, &why);
  auto d_windows = AprilTagDetector::create(DetectorOptions{}, &why);
  ASSERT_TRUE(d_whole && d_windows) << why;
  TrackerOptions o;
  o.full_every = 7;
  TagTracker whole(*d_whole, o), windowed(*d_windows, o);
  const cv::Size size(s.rig.image_width, s.rig.image_height);
  int window_frames = 0, fallbacks = 0;
  for (int k = 0; k < 24; ++k) {
    Pose2 p = s.start;
    p.theta += 2e-3 * k + (k == 10 ? 0.35 : 0.0);  // frame 10 turns a tag out of its window
    cv::Mat img;
    ASSERT_TRUE(r->render(p, Eye::Left, &img, &why)) << why;
    const std::vector<TagDetection> expected = whole.detect(img);
    std::vector<TagDetection> got;
    const std::vector<cv::Rect> windows = windowed.nextWindows(size);
    if (windows.empty()) {
      got = windowed.detect(img);
    } else {
      ++window_frames;
      cv::Mat part;
      ASSERT_TRUE(r->renderWindows(p, Eye::Left, windows, &part, &why)) << why;
      if (auto found = windowed.detectInWindows(part)) {
        got = *found;
      } else {
        ++fallbacks;
        got = windowed.detectFull(img);
      }
    }
    EXPECT_TRUE(sameDetections(expected, got)) << "frame " << k;
    EXPECT_FALSE(expected.empty()) << "frame " << k;
  }
  EXPECT_GE(window_frames, 15);
  EXPECT_GE(fallbacks, 1);
  EXPECT_EQ(whole.fullDetections(), windowed.fullDetections());
  EXPECT_EQ(whole.windowDetections(), windowed.windowDetections());
}

// nextWindows() says what detectInWindows() reads: nothing before the first detection, every
// full_every-th frame or with tracking off; windows inside the image otherwise.
TEST(WindowRender, NextWindowsFollowsTheTracker) {
  const Scene s = defaultScene();
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  auto det = AprilTagDetector::create(DetectorOptions{}, &why);
  ASSERT_TRUE(r && det) << why;
  cv::Mat img;
  ASSERT_TRUE(r->render(s.start, Eye::Left, &img, &why)) << why;
  TrackerOptions o;
  o.full_every = 3;
  TagTracker t(*det, o);
  EXPECT_TRUE(t.nextWindows(img.size()).empty());
  const auto first = t.detect(img);
  ASSERT_FALSE(first.empty());
  const auto w = t.nextWindows(img.size());
  ASSERT_EQ(w.size(), first.size());
  for (const cv::Rect& win : w) {
    EXPECT_EQ(win & cv::Rect(cv::Point(0, 0), img.size()), win);
    EXPECT_GE(win.width, 16);
  }
  ASSERT_TRUE(t.detectInWindows(img).has_value());
  EXPECT_FALSE(t.nextWindows(img.size()).empty());
  ASSERT_TRUE(t.detectInWindows(img).has_value());
  EXPECT_TRUE(t.nextWindows(img.size()).empty());  // the third frame is a full one
  EXPECT_FALSE(t.detectInWindows(img).has_value());
  t.detectFull(img);
  o.enabled = false;
  TagTracker off(*det, o);
  off.detect(img);
  EXPECT_TRUE(off.nextWindows(img.size()).empty());
}
