#include "nbv/bundle/bundle_loop.hpp"

#include "nbv/detect/tag_family.hpp"

namespace nbv {
namespace {

TagCornerPixels cornersOf(const TagDetection& d) {
  TagCornerPixels c;
  for (int k = 0; k < 4; ++k) c[k] = Vec2(d.corners[k].x, d.corners[k].y);
  return c;
}

}  // namespace

double tagBlackHalfSide(const std::string& family, int border_bits, double printed_m) {
  auto fam = TagFamily::create(family, border_bits, nullptr);
  if (!fam) return 0.0;
  return 0.5 * printed_m * fam->widthAtBorder() / fam->totalWidth();
}

BundleOptions bundleLoopOptions(const StereoRig& rig, const Scene* scene,
                                const BundleLoopSettings& settings, const std::string& family,
                                int border_bits, double tag_size_m) {
  BundleOptions o;
  o.rig = rig;
  if (settings.calibration) o.calibration = *settings.calibration;
  o.corner_sigma_px = settings.corner_px;
  o.keyframe_px = settings.keyframe_px;
  o.threads = settings.threads;
  if (scene) {
    for (const SceneTag& t : scene->tags) {
      BundleTagPrior p;
      p.half_side_m = tagBlackHalfSide(scene->family, scene->border_bits, t.size_m);
      p.yaw = t.yaw;
      p.height_m = 0.0;
      o.tags[t.id] = p;
    }
  } else if (tag_size_m > 0) {
    o.default_tag.half_side_m = tagBlackHalfSide(family, border_bits, tag_size_m);
  }
  return o;
}

BundleFrame bundleFrameOf(int frame, const Pose2* odometry, const Pose2* truth,
                          const FrameReport& report) {
  BundleFrame f;
  f.frame = frame;
  if (odometry) f.odometry = *odometry;
  if (truth) f.truth = *truth;
  for (const TagMeasurement& m : report.result.measurements)
    f.tags.push_back({m.id, cornersOf(m.left), cornersOf(m.right)});
  return f;
}

}  // namespace nbv
