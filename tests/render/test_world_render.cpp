// The world's image side (lib/doc/world.md): an eye's rotation shifts that eye's image and no
// other; the image model (distortion, defocus, exposure, shot and read noise, 8 bits) is
// deterministic per (seed, frame, eye, pixel), has the stated statistics, and gives a window the
// whole image's pixels when the window is rendered grown by the model's margin.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "nbv/io/scene_file.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv/render/image_model.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;

namespace {

Scene defaultScene() {
  std::string why;
  auto s = loadScene(nbv::test::defaultScenePath(), &why);
  EXPECT_TRUE(s.has_value()) << why;
  return s ? *s : Scene{};
}

cv::Mat renderEye(CameraRenderer& r, const Pose2& pose, Eye eye) {
  cv::Mat img;
  std::string why;
  EXPECT_TRUE(r.render(pose, eye, &img, &why)) << why;
  return img;
}

/// The shift of b against a (phase correlation), pixels.
cv::Point2d shiftOf(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat fa, fb;
  a.convertTo(fa, CV_64F);
  b.convertTo(fb, CV_64F);
  return cv::phaseCorrelate(fa, fb);
}

ImageModel realisticModel(double corner_px) {
  World w = World::realistic();
  WorldRealization r = realizeWorld(w, StereoRig{}, 0);
  r.rig.k1 = corner_px / cornerDisplacementPx(r.truth, 1.0);
  return imageModelOf(w, r, Eye::Left);
}

}  // namespace

// A pitch of the right eye moves its image down by f pitch rows, a yaw right by f yaw columns;
// the left eye's image stays bit for bit the same.
TEST(WorldRender, AnEyesRotationShiftsThatEyeOnly) {
  const Scene scene = defaultScene();
  std::string why;
  auto plain = CameraRenderer::create(scene, &why);
  auto turned = CameraRenderer::create(scene, &why);
  ASSERT_TRUE(plain && turned) << why;
  const double f = scene.rig.focal_px;
  const Pose2 pose = scene.start;
  const cv::Mat right = renderEye(*plain, pose, Eye::Right);
  turned->setEyeRotation(Eye::Right, 2.0 / f, 0.0);
  const cv::Point2d down = shiftOf(right, renderEye(*turned, pose, Eye::Right));
  EXPECT_NEAR(down.x, 0.0, 0.1);
  EXPECT_NEAR(down.y, 2.0, 0.15);
  const cv::Mat left = renderEye(*plain, pose, Eye::Left);
  EXPECT_EQ(cv::norm(left, renderEye(*turned, pose, Eye::Left), cv::NORM_INF), 0.0);
  turned->setEyeRotation(Eye::Right, 0.0, 3.0 / f);
  const cv::Point2d side = shiftOf(right, renderEye(*turned, pose, Eye::Right));
  EXPECT_NEAR(side.x, 3.0, 0.15);
  EXPECT_NEAR(side.y, 0.0, 0.1);
  turned->setEyeRotation(Eye::Right, 0.0, 0.0);
  EXPECT_EQ(cv::norm(right, renderEye(*turned, pose, Eye::Right), cv::NORM_INF), 0.0);
}

TEST(WorldRender, TheIdealModelIsTheIdentity) {
  const WorldRealization r = realizeWorld(World::ideal(), StereoRig{}, 0);
  EXPECT_TRUE(imageModelOf(World::ideal(), r, Eye::Left).isIdentity());
  EXPECT_FALSE(imageModelOf(World::realistic(), r, Eye::Left).isIdentity());
}

// The same seed, frame and eye give the same pixels; another frame or eye other noise.
TEST(WorldRender, NoiseIsDeterministicPerFrameAndEye) {
  const cv::Mat flat(120, 160, CV_8UC1, cv::Scalar(100));
  ImageModel m = realisticModel(0.0);
  m.prepare(flat.cols, flat.rows);
  cv::Mat a, b, c, d;
  applyImageModel(m, 4, flat, {}, &a);
  applyImageModel(m, 4, flat, {}, &b);
  applyImageModel(m, 5, flat, {}, &c);
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  EXPECT_GT(cv::norm(a, c, cv::NORM_L1), 0.0);
  ImageModel other_eye = m;
  other_eye.eye = 1;
  applyImageModel(other_eye, 4, flat, {}, &d);
  EXPECT_GT(cv::norm(a, d, cv::NORM_L1), 0.0);
}

// On a flat image of level L the noise has variance shot L + read^2 (and the mean stays L);
// exposure scales the level.
TEST(WorldRender, NoiseHasTheStatedVariance) {
  const cv::Mat flat(400, 500, CV_8UC1, cv::Scalar(100));
  ImageModel m = realisticModel(0.0);
  m.sensor.defocus_sigma_px = 0;
  cv::Mat out;
  applyImageModel(m, 0, flat, {}, &out);
  cv::Scalar mean, sd;
  cv::meanStdDev(out, mean, sd);
  const double expected = std::sqrt(m.sensor.shot_noise_dn2_per_dn * 100 +
                                    m.sensor.read_noise_sd_dn * m.sensor.read_noise_sd_dn);
  // Rounding to integers adds 1/12 DN^2.
  EXPECT_NEAR(sd[0], std::sqrt(expected * expected + 1.0 / 12), 0.03);
  EXPECT_NEAR(mean[0], 100.0, 0.02);
  m.sensor.exposure_gain = 1.5;
  applyImageModel(m, 0, flat, {}, &out);
  cv::meanStdDev(out, mean, sd);
  EXPECT_NEAR(mean[0], 150.0, 0.02);
  m.sensor.exposure_gain = 3.0;  // clipped at 255
  applyImageModel(m, 0, flat, {}, &out);
  cv::meanStdDev(out, mean, sd);
  EXPECT_NEAR(mean[0], 255.0, 1e-9);
}

// A step edge blurred by sigma follows the Gaussian's integral across it.
TEST(WorldRender, DefocusBlursAnEdgeBySigma) {
  cv::Mat step(40, 80, CV_8UC1, cv::Scalar(20));
  step(cv::Rect(40, 0, 40, 40)).setTo(220);
  ImageModel m;
  m.sensor.defocus_sigma_px = 1.0;
  cv::Mat out;
  applyImageModel(m, 0, step, {}, &out);
  for (int x = 35; x < 45; ++x) {
    // Pixel x's centre lies x + 0.5 - 40 from the edge.
    const double t = (x + 0.5 - 40) / 1.0;
    const double expected = 20 + 200 * 0.5 * std::erfc(-t / std::sqrt(2.0));
    // The discrete kernel of a pixel-sampled step: within 3 DN of the continuous profile.
    EXPECT_NEAR(out.at<std::uint8_t>(20, x), expected, 3.0) << x;
  }
  EXPECT_EQ(out.at<std::uint8_t>(20, 0), 20);
  EXPECT_EQ(out.at<std::uint8_t>(20, 79), 220);
}

// The distortion moves what the image shows radially: on a ramp I = x / 4, the corner pixels
// show the ramp from (their distance to the centre) (1 + k1 r^2) away; the table and the
// computed sampling agree bit for bit.
TEST(WorldRender, DistortionMovesTheImageRadially) {
  cv::Mat ramp(768, 1024, CV_8UC1);
  for (int y = 0; y < ramp.rows; ++y)
    for (int x = 0; x < ramp.cols; ++x)
      ramp.at<std::uint8_t>(y, x) = cv::saturate_cast<uchar>(x / 4);
  ImageModel m;
  const StereoRig rig;
  m.focal_px = rig.focal_px;
  m.cx = rig.cx;
  m.cy = rig.cy;
  m.k1 = 8.0 / cornerDisplacementPx(rig, 1.0);  // 8 px at the corner
  cv::Mat computed, tabled;
  applyImageModel(m, 0, ramp, {}, &computed);
  m.prepare(ramp.cols, ramp.rows);
  ASSERT_TRUE(m.warp);
  applyImageModel(m, 0, ramp, {}, &tabled);
  EXPECT_EQ(cv::norm(computed, tabled, cv::NORM_INF), 0.0);
  // Near the right edge at mid height: shown from about 8 (r / r_corner)^3 px farther out.
  const int x = 1000, y = 384;
  const double dx = (x + 0.5 - m.cx) / m.focal_px;
  const double shift = (x + 0.5 - m.cx) * m.k1 * dx * dx;
  double sum = 0;
  for (int i = -8; i < 8; ++i)
    sum += tabled.at<std::uint8_t>(y, x + i) - ramp.at<std::uint8_t>(y, x + i);
  EXPECT_NEAR(sum / 16, shift / 4, 0.3);
  EXPECT_GT(shift, 1.5);
  // The centre does not move.
  EXPECT_EQ(tabled.at<std::uint8_t>(384, 512), ramp.at<std::uint8_t>(384, 512));
}

// The loop's windows: rendering the windows grown by the model's margin and modelling the windows
// gives the pixels of the whole render modelled, bit for bit (distortion, blur and noise on).
TEST(WorldRender, WindowsGetTheWholeImagesPixels) {
  const Scene scene = defaultScene();
  std::string why;
  auto renderer = CameraRenderer::create(scene, &why);
  ASSERT_TRUE(renderer) << why;
  ImageModel m = realisticModel(1.5);
  m.prepare(scene.rig.image_width, scene.rig.image_height);
  const Pose2 pose = scene.start;
  const cv::Mat whole = renderEye(*renderer, pose, Eye::Left);
  cv::Mat whole_image;
  applyImageModel(m, 9, whole, {}, &whole_image);
  const std::vector<cv::Rect> windows{
      {300, 200, 120, 90}, {0, 0, 40, 30}, {990, 700, 60, 90}, {350, 240, 100, 100}};
  const int g = m.margin(scene.rig.image_width, scene.rig.image_height);
  EXPECT_GE(g, 2 + 2 + 1);  // blur radius 2, 1.5 px of distortion, 2 for bilinear reads
  std::vector<cv::Rect> grown;
  for (const cv::Rect& w : windows)
    grown.push_back({w.x - g, w.y - g, w.width + 2 * g, w.height + 2 * g});
  cv::Mat partial, partial_image;
  ASSERT_TRUE(renderer->renderWindows(pose, Eye::Left, grown, &partial, &why)) << why;
  applyImageModel(m, 9, partial, windows, &partial_image);
  const cv::Rect image(0, 0, whole.cols, whole.rows);
  for (const cv::Rect& w : windows) {
    const cv::Rect c = w & image;
    EXPECT_EQ(cv::norm(whole_image(c), partial_image(c), cv::NORM_INF), 0.0) << c;
  }
  // Outside the windows: 0, as renderWindows leaves it.
  cv::Mat outside = partial_image.clone();
  for (const cv::Rect& w : windows) outside(w & image).setTo(0);
  EXPECT_EQ(cv::countNonZero(outside), 0);
  // And the model did change the render.
  EXPECT_GT(cv::norm(whole, whole_image, cv::NORM_L1), 0.0);
}
