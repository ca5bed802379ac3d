// Off-screen rendering of a Scene with OSMesa (llvmpipe software rasterizer): one eye of the
// rectified stereo rig per CameraRenderer, both eyes with StereoRenderer.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/geometry/pose2.hpp"
#include "nbv/scene/scene.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Ground truth: the continuous pixel (u, v) at which the centre of a tag at global position
/// p_G appears in one eye when the rig is at `rig_pose` (u from nbv::project(), pixel i covering
/// [i, i+1)). Tags stand at camera height, so v = cy. std::nullopt when the point is not in
/// front of the camera (z <= 0).
std::optional<cv::Point2d> projectTagCentre(const StereoRig& rig, const Pose2& rig_pose,
                                            const Vec2& p_G, Eye eye);

/// One OSMesa context (RAII, non-copyable) that renders one eye of the scene's rig.
///
/// Projection (must match the rig exactly): a point at eye coordinates (X right, Y up, Z forward)
/// lands at column u = f X / Z + cx and row v = cy - f Y / Z, where pixel (i, j) covers
/// [i, i+1) x [j, j+1). The eye sits at camera-frame x = -b/2 (left) or +b/2 (right), height
/// scene.camera_height_m, optical axis along the rig heading. Tags are vertical squares of side
/// size_m (the full printed tag including the white border) centred at camera height, textured
/// from apriltag_to_image() upsampled by nearest neighbour and mipmapped (trilinear filtering),
/// with a plain back face. The ground (z = 0) carries a procedural texture seeded by
/// scene.ground_seed; the background is scene.background_gray.
///
/// render() makes this context current on the calling thread, so two renderers may be used
/// concurrently from two threads; one renderer must not be used by two threads at once.
class CameraRenderer {
 public:
  /// nullptr + *why when the rig is invalid, the size exceeds what OSMesa can serve, the tag
  /// family is unknown or a tag id is outside the family, or the context cannot be created.
  static std::unique_ptr<CameraRenderer> create(const Scene& scene, std::string* why);
  ~CameraRenderer();
  CameraRenderer(const CameraRenderer&) = delete;
  CameraRenderer& operator=(const CameraRenderer&) = delete;

  /// Renders the eye of the rig at `rig_pose` into *gray: CV_8UC1, rig size, row 0 at the top.
  bool render(const Pose2& rig_pose, Eye eye, cv::Mat* gray, std::string* why);
  /// Renders only the pixels inside `windows` (image rectangles, row 0 at the top, clipped to the
  /// image; they may overlap) into *gray, of the rig's size: each of them equals the pixel of
  /// render() at the same pose, bit for bit (the same viewport and projection, with a scissor
  /// per window); every other pixel is 0. The cost grows with the windows' area, not the image's.
  bool renderWindows(const Pose2& rig_pose, Eye eye, const std::vector<cv::Rect>& windows,
                     cv::Mat* gray, std::string* why);

  const Scene& scene() const { return scene_; }

  /// A small rotation of one eye relative to the rig (a calibration error, lib/doc/world.md),
  /// applied to the eye's view: pitch about the eye's x axis (the baseline; positive moves the
  /// image down by about f pitch rows), yaw about its vertical axis (positive moves the image
  /// right by about f yaw columns). Zero, the default, renders exactly as without it.
  void setEyeRotation(Eye eye, double pitch_rad, double yaw_rad);

 private:
  struct Impl;
  explicit CameraRenderer(std::unique_ptr<Impl> impl, const Scene& scene);
  /// render() (windows == nullptr) and renderWindows().
  bool draw(const Pose2& rig_pose, Eye eye, const std::vector<cv::Rect>* windows, cv::Mat* gray,
            std::string* why);
  std::unique_ptr<Impl> impl_;
  Scene scene_;
  double pitch_[2] = {0, 0}, yaw_[2] = {0, 0};  ///< setEyeRotation, per eye (left, right)
};

/// The default for StereoRenderer::create: false. Measured with bench_render_detect on the
/// 2-core machine (llvmpipe already runs 2 rasterizer threads per context by default), rendering
/// the eyes on two threads gave no reliable gain (13.2 vs 13.1 ms per pair, and slower with
/// LP_NUM_THREADS=1), so the eyes are rendered one after the other.
bool defaultParallelEyes();

/// Both eyes: two CameraRenderer objects (one context each).
class StereoRenderer {
 public:
  /// parallel: render the right eye on a second thread while the calling thread renders the left.
  static std::unique_ptr<StereoRenderer> create(const Scene& scene, bool parallel,
                                                std::string* why);
  /// As above with parallel = defaultParallelEyes().
  static std::unique_ptr<StereoRenderer> create(const Scene& scene, std::string* why) {
    return create(scene, defaultParallelEyes(), why);
  }
  bool render(const Pose2& rig_pose, cv::Mat* left, cv::Mat* right, std::string* why);
  bool parallel() const { return parallel_; }
  const Scene& scene() const { return left_->scene(); }

 private:
  StereoRenderer() = default;
  std::unique_ptr<CameraRenderer> left_, right_;
  bool parallel_ = false;
};

}  // namespace nbv
