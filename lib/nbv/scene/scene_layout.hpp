// Layout checks and the paper's random target layouts (Sec. V): tags uniform in the unit circle,
// the camera 1.5 m west of the cluster centre facing east.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "nbv/scene/scene.hpp"

namespace nbv {

/// True when, from the rig at `pose`, every tag of the scene is fully inside the common field of
/// view of both eyes (both vertical edges inCommonView(), top and bottom inside the image), faces
/// the camera (its front within 60 deg of the line of sight from each eye), does not overlap
/// another tag and is not occluded by one: seen from each eye, the angular intervals that the tags
/// span must be disjoint (with a margin of margin_rad). Otherwise false, *why naming the tag.
bool checkLayout(const Scene& scene, const Pose2& pose, std::string* why, double margin_rad = 0.01);

struct RandomSceneOptions {
  int n_targets = 4;
  std::uint64_t seed = 1;
  double tag_size_m = 0.2;  ///< printed size incl. white border: detects well at 0.5-2.5 m
  double radius_m = 1.0;    ///< tags uniform in the disc of this radius around (0, 0)
  int max_attempts = 100000;
};

/// Draws tag positions uniformly in the disc (ids 0..n-1, each facing the camera start),
/// redrawing the whole layout until checkLayout() holds from `base.start` (the camera at
/// (-1.5, 0) heading 0 unless base says otherwise). Rig, family, height, ground and background
/// come from `base`. The draw uses raw std::mt19937_64 output, so a seed gives the same scene on
/// every platform. std::nullopt + *why when no valid layout is found within max_attempts.
std::optional<Scene> randomScene(const RandomSceneOptions& options, const Scene& base,
                                 std::string* why);

/// The base of randomScene(): default rig, camera at (-1.5, 0) heading east, no tags.
Scene paperBaseScene();

}  // namespace nbv
