// A fisheye stereo pair end to end: nbv's renders (a rectified pinhole pair) are distorted with a
// known equidistant (Kannala-Brandt) model and turned by a small rotation per eye, the sequence is
// replayed with a Kalibr camchain of that model (camera_model pinhole, distortion_model
// equidistant), and the tags it localizes after the fisheye rectification must be where the
// scene has them.
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nbv/io/rig_file.hpp"
#include "nbv_test/data.hpp"
#include "pipeline/replay_fixture.hpp"

namespace nbv::replay_test {
namespace {

[[maybe_unused]] auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ReplayCleanup);

constexpr int kFrames = 3;
// The fisheye lens: k1..k4 of theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 +
// k4 theta^8), the pinhole render's focal length at the centre.
const double kFisheyeD[4] = {-0.013, 0.021, -0.012, 0.003};

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

cv::Matx33d rotation(double ax_deg, double ay_deg, double az_deg) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(ax_deg, ay_deg, az_deg) * (CV_PI / 180.0), R);
  return R;
}

// The fisheye image of a pinhole render: each fisheye pixel's ray (cv::fisheye's model with K, D)
// in the fisheye camera's frame, turned into the render's frame (p_pinhole = R_pf p_fisheye),
// projected with the render's K and sampled bilinearly (black outside the render).
cv::Mat distort(const cv::Mat& render, const cv::Matx33d& K_render, const cv::Matx33d& K,
                const cv::Mat& D, const cv::Matx33d& R_pf) {
  std::vector<cv::Point2d> pixels, rays;
  pixels.reserve(render.total());
  for (int y = 0; y < render.rows; ++y)
    for (int x = 0; x < render.cols; ++x) pixels.emplace_back(x, y);
  cv::fisheye::undistortPoints(pixels, rays, K, D);
  cv::Mat map_x(render.size(), CV_32FC1), map_y(render.size(), CV_32FC1);
  for (int y = 0, i = 0; y < render.rows; ++y)
    for (int x = 0; x < render.cols; ++x, ++i) {
      const cv::Vec3d p = R_pf * cv::Vec3d(rays[i].x, rays[i].y, 1.0);
      float u = -1.0f, v = -1.0f;
      if (p[2] > 0.0) {
        const cv::Vec3d q = K_render * (p / p[2]);
        u = static_cast<float>(q[0]);
        v = static_cast<float>(q[1]);
      }
      map_x.at<float>(y, x) = u;
      map_y.at<float>(y, x) = v;
    }
  cv::Mat out;
  cv::remap(render, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

std::string kalibrCam(int i, const cv::Matx33d& K, const cv::Size& size, const cv::Matx44d* T) {
  std::string s = "cam" + std::to_string(i) + ":\n";
  if (T) {
    s += "  T_cn_cnm1:\n";
    for (int r = 0; r < 4; ++r)
      s += "  - [" + num((*T)(r, 0)) + ", " + num((*T)(r, 1)) + ", " + num((*T)(r, 2)) + ", " +
           num((*T)(r, 3)) + "]\n";
  }
  s += "  cam_overlaps: [" + std::to_string(1 - i) +
       "]\n  camera_model: pinhole\n  distortion_coeffs: [" + num(kFisheyeD[0]) + ", " +
       num(kFisheyeD[1]) + ", " + num(kFisheyeD[2]) + ", " + num(kFisheyeD[3]) +
       "]\n  distortion_model: equidistant\n  intrinsics: [" + num(K(0, 0)) + ", " + num(K(1, 1)) +
       ", " + num(K(0, 2)) + ", " + num(K(1, 2)) + "]\n  resolution: [" +
       std::to_string(size.width) + ", " + std::to_string(size.height) + "]\n  rostopic: /cam" +
       std::to_string(i) + "/image_raw\n";
  return s;
}

TEST(FisheyeReplay, DistortedRendersRectifiedTriangulateToTheTruth) {
  TempDir scratch;
  const fs::path rec = scratch.path() / "rec", live = scratch.path() / "live";
  CommandResult c =
      runNbv({"run", "--scene", nbv::test::defaultScenePath(), "--steps", std::to_string(kFrames),
              "--step-mm", "2", "--out", live.string(), "--record", rec.string()},
             scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  std::string why;
  const auto recorded = loadRigFile((rec / "rig.yaml").string(), &why);
  ASSERT_TRUE(recorded) << why;
  const StereoRig& rig = recorded->rig;
  const cv::Size size(rig.image_width, rig.image_height);
  // The render's camera matrix (OpenCV's pixel convention) and the fisheye lens with the same
  // focal length at the centre.
  const cv::Matx33d K_render(rig.focal_px, 0, rig.cx - 0.5, 0, rig.focal_px, rig.cy - 0.5, 0, 0, 1);
  const cv::Matx33d K(rig.focal_px, 0, rig.cx - 0.5 + 3.0, 0, rig.focal_px, rig.cy - 0.5 - 2.0, 0,
                      0, 1);
  const cv::Mat D(1, 4, CV_64F, const_cast<double*>(kFisheyeD));
  // Each fisheye camera turned a little from its render (p_render = R_pf p_fisheye).
  const cv::Matx33d R_pf[2] = {rotation(0.6, 0.0, 0.0), rotation(0.0, 1.0, 0.3)};
  const fs::path fish = scratch.path() / "fish";
  for (const char* eye : {"left", "right"}) {
    fs::create_directories(fish / eye);
    for (int k = 0; k < kFrames; ++k) {
      char name[16];
      std::snprintf(name, sizeof name, "%06d.png", k);
      const cv::Mat render = cv::imread((rec / eye / name).string(), cv::IMREAD_UNCHANGED);
      ASSERT_FALSE(render.empty()) << (rec / eye / name);
      const cv::Matx33d& R = R_pf[std::string(eye) == "left" ? 0 : 1];
      ASSERT_TRUE(cv::imwrite((fish / eye / name).string(), distort(render, K_render, K, D, R)));
    }
  }
  for (const char* f : {"poses.csv", "targets.csv"}) fs::copy_file(rec / f, fish / f);
  // T_C1C0 of the fisheye cameras: p_f1 = R_pf1^T p_r1, p_r1 = p_r0 - (b, 0, 0), p_r0 = R_pf0 p_f0.
  const cv::Matx33d R10 = R_pf[1].t() * R_pf[0];
  const cv::Vec3d t10 = R_pf[1].t() * cv::Vec3d(-rig.baseline_m, 0, 0);
  const cv::Matx44d T10(R10(0, 0), R10(0, 1), R10(0, 2), t10[0], R10(1, 0), R10(1, 1), R10(1, 2),
                        t10[1], R10(2, 0), R10(2, 1), R10(2, 2), t10[2], 0, 0, 0, 1);
  const std::string chain = (scratch.path() / "camchain.yaml").string();
  writeText(chain, kalibrCam(0, K, size, nullptr) + kalibrCam(1, K, size, &T10));

  const std::string out = scratch / "out";
  c = runNbv({"replay", fish.string(), "--rig", chain, "--out", out, "--step-mm", "2"},
             scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const auto s = readJson(out + "/summary.json");
  EXPECT_EQ(s["rectified"], true);
  EXPECT_EQ(s["rig"]["format"], "Kalibr camchain");
  // The rectified focal length is the lens's at the centre (within 10%; here equal).
  EXPECT_NEAR(s["rig"]["focal_px"].get<double>() / rig.focal_px, 1.0, 0.10);
  EXPECT_NEAR(s["rig"]["baseline_m"].get<double>(), rig.baseline_m, 1e-9);
  // Every tag the live run localized is localized, where the scene has it.
  const Table truth = readTable((rec / "targets.csv").string());
  const auto ls = readJson((live / "summary.json").string());
  ASSERT_FALSE(ls["targets"].empty());
  for (const auto& [id, t] : ls["targets"].items()) {
    ASSERT_TRUE(s["targets"].contains(id)) << "target " << id << " not localized";
    bool found = false;
    for (std::size_t r = 0; r < truth.rows.size(); ++r) {
      if (truth.text(r, "id") != id) continue;
      found = true;
      const double ex = s["targets"][id]["estimate"][0].get<double>() - truth.num(r, "x");
      const double ey = s["targets"][id]["estimate"][1].get<double>() - truth.num(r, "y");
      EXPECT_LT(std::hypot(ex, ey), 0.01) << "target " << id << " (" << ex << ", " << ey << ")";
    }
    EXPECT_TRUE(found) << "target " << id;
  }
}

}  // namespace
}  // namespace nbv::replay_test
