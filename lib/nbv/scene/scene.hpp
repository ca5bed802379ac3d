// A scene: AprilTag targets standing on a textured ground plane, the camera's start pose and the
// rig. Plain data and pure helpers (no files, images or OpenGL): the renderer draws it, the
// layout checks (scene_layout.hpp) test it, nbv/io/scene_file.hpp reads and writes it.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// One AprilTag target: a vertical square at camera height whose centre is the target position.
struct SceneTag {
  int id = 0;
  Vec2 position = Vec2::Zero();  ///< centre, global frame, metres
  double size_m = 0.2;           ///< printed size including the white border, metres
  /// Direction the tag's face looks at (its outward normal), radians CCW from east. A file that
  /// leaves it out gets facingYaw(position, start.r): the tag faces the camera's start position.
  double yaw = 0.0;
};

struct Scene {
  std::string name = "scene";
  std::string family = "tag36h11";  ///< AprilTag family of every tag
  /// Black border of every tag, bits: 1 as the library prints them, 2 as Kalibr's aprilgrid. The
  /// printed size (SceneTag::size_m) includes the outer white ring either way.
  int border_bits = 1;
  std::vector<SceneTag> tags;
  Pose2 start;                    ///< camera start pose
  StereoRig rig;                  ///< inline in the file, or read from a rig file it names
  double camera_height_m = 0.5;   ///< height of the optical centres (and tag centres) above ground
  int ground_seed = 1;            ///< seed of the ground texture
  double background_gray = 0.55;  ///< background (sky) intensity in [0, 1]

  const SceneTag* findTag(int id) const {
    for (const auto& t : tags)
      if (t.id == id) return &t;
    return nullptr;
  }
};

/// The most tags a scene may hold: the renderer keeps a texture of about 2 MB per tag, so a
/// scene's memory stays below about 1 GB (scene files with more are refused when read).
constexpr int kMaxSceneTags = 256;

/// The number of codes (valid ids 0..n-1) of an AprilTag family the library ships, 0 for an
/// unknown name: what the scene reader checks ids against (the detector's TagFamily::count()
/// gives the same, tested).
inline int tagFamilyCodes(const std::string& family) {
  struct Entry {
    const char* name;
    int codes;
  };
  static constexpr Entry kCodes[] = {
      {"tag36h11", 587},         {"tag36h10", 2320},         {"tag25h9", 35},
      {"tag16h5", 30},           {"tagCircle21h7", 38},      {"tagCircle49h12", 65535},
      {"tagCustom48h12", 42211}, {"tagStandard41h12", 2115}, {"tagStandard52h13", 48714}};
  for (const Entry& e : kCodes)
    if (family == e.name) return e.codes;
  return 0;
}

/// The yaw of a tag at `tag_position` whose face looks at `target`: atan2 of target - position.
inline double facingYaw(const Vec2& tag_position, const Vec2& target) {
  const Vec2 to = target - tag_position;
  return std::atan2(to.y(), to.x());
}

}  // namespace nbv
