#include "nbv/scene/scene_layout.hpp"

#include <cmath>
#include <random>
#include <sstream>
#include <vector>

namespace nbv {

bool checkLayout(const Scene& scene, const Pose2& pose, std::string* why, double margin_rad) {
  const StereoRig& rig = scene.rig;
  auto fail = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  struct Span {
    double lo, hi;
  };
  for (Eye eye : {Eye::Left, Eye::Right}) {
    const Vec2 eye_G = pose.toGlobal(Vec2(eyeOffset(rig, eye), 0.0));
    std::vector<Span> spans;
    for (const SceneTag& t : scene.tags) {
      const std::string name = "tag " + std::to_string(t.id);
      const Vec2 n(std::cos(t.yaw), std::sin(t.yaw));
      const Vec2 right(-std::sin(t.yaw), std::cos(t.yaw));
      const Vec2 to_eye = (eye_G - t.position).normalized();
      if (n.dot(to_eye) < 0.5) return fail(name + " does not face the camera");
      const double hs = 0.5 * t.size_m;
      const Vec2 a = pose.toCamera(t.position - hs * right);
      const Vec2 b = pose.toCamera(t.position + hs * right);
      if (!inCommonView(rig, a) || !inCommonView(rig, b))
        return fail(name + " is not fully in the common field of view");
      // Rows of the top and bottom edges: v = cy -+ f hs / z at the nearer vertical edge.
      const double z_min = std::min(a.y(), b.y());
      const double dv = rig.focal_px * hs / z_min;
      if (rig.cy - dv < 0.0 || rig.cy + dv > rig.image_height)
        return fail(name + " does not fit the image height");
      // Bearing of each edge as seen from this eye (camera axes, shifted to the eye).
      const double off = eyeOffset(rig, eye);
      const double ta = std::atan2(a.x() - off, a.y()), tb = std::atan2(b.x() - off, b.y());
      spans.push_back({std::min(ta, tb), std::max(ta, tb)});
    }
    for (std::size_t i = 0; i < spans.size(); ++i)
      for (std::size_t j = i + 1; j < spans.size(); ++j)
        if (spans[i].lo < spans[j].hi + margin_rad && spans[j].lo < spans[i].hi + margin_rad) {
          std::ostringstream msg;
          msg << "tags " << scene.tags[i].id << " and " << scene.tags[j].id
              << " overlap or occlude each other";
          return fail(msg.str());
        }
  }
  for (std::size_t i = 0; i < scene.tags.size(); ++i)
    for (std::size_t j = i + 1; j < scene.tags.size(); ++j)
      if ((scene.tags[i].position - scene.tags[j].position).norm() <
          0.5 * (scene.tags[i].size_m + scene.tags[j].size_m))
        return fail("tags " + std::to_string(scene.tags[i].id) + " and " +
                    std::to_string(scene.tags[j].id) + " overlap");
  return true;
}

Scene paperBaseScene() {
  Scene s;
  s.name = "random";
  s.start.r = Vec2(-1.5, 0.0);
  s.start.theta = 0.0;
  return s;
}

std::optional<Scene> randomScene(const RandomSceneOptions& o, const Scene& base, std::string* why) {
  if (o.n_targets < 1) {
    if (why) *why = "the number of targets must be >= 1, got " + std::to_string(o.n_targets);
    return std::nullopt;
  }
  if (!(o.tag_size_m > 0.0) || !(o.radius_m > 0.0)) {
    if (why) *why = "tag size and radius must be > 0";
    return std::nullopt;
  }
  std::mt19937_64 gen(o.seed);
  auto uniform = [&] { return static_cast<double>(gen() >> 11) * 0x1.0p-53; };
  Scene s = base;
  for (int attempt = 0; attempt < o.max_attempts; ++attempt) {
    s.tags.clear();
    for (int i = 0; i < o.n_targets; ++i) {
      // Uniform in the disc: radius sqrt(U) R, angle 2 pi U.
      const double r = o.radius_m * std::sqrt(uniform()), phi = 2.0 * kPi * uniform();
      SceneTag t;
      t.id = i;
      t.size_m = o.tag_size_m;
      t.position = Vec2(r * std::cos(phi), r * std::sin(phi));
      t.yaw = facingYaw(t.position, s.start.r);
      s.tags.push_back(t);
    }
    if (checkLayout(s, s.start, nullptr)) {
      std::ostringstream name;
      name << "random_n" << o.n_targets << "_seed" << o.seed;
      s.name = name.str();
      return s;
    }
  }
  if (why)
    *why = "no layout of " + std::to_string(o.n_targets) + " tags satisfies the visibility " +
           "constraints within " + std::to_string(o.max_attempts) + " attempts";
  return std::nullopt;
}

}  // namespace nbv
