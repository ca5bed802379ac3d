// Scene files (data/scenes/*.yaml): AprilTag targets standing on a textured ground plane, the
// camera's start pose and the rig. Read and written with OpenCV FileStorage.
#pragma once

#include <optional>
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
  /// leaves it out gets the direction from the tag towards the camera's start position.
  double yaw = 0.0;
};

struct Scene {
  std::string name = "scene";
  std::string family = "tag36h11";  ///< AprilTag family of every tag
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

/// Reads a scene. On failure std::nullopt, *why naming the file and the key or value at fault.
std::optional<Scene> loadScene(const std::string& path, std::string* why);
/// Writes a scene (rig inline). False with *why on failure.
bool saveScene(const std::string& path, const Scene& scene, std::string* why);

}  // namespace nbv
