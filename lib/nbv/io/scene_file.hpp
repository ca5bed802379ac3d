// Scene files (data/scenes/*.yaml, lib/CONVENTIONS.md): the Scene of nbv/scene/scene.hpp, read
// with the YAML reader (yaml_reader.hpp) and written with OpenCV FileStorage.
#pragma once

#include <optional>
#include <string>

#include "nbv/scene/scene.hpp"

namespace nbv {

/// Reads a scene. On failure std::nullopt, *why naming the file and the key or value at fault.
std::optional<Scene> loadScene(const std::string& path, std::string* why);
/// Writes a scene (rig inline). False with *why on failure.
bool saveScene(const std::string& path, const Scene& scene, std::string* why);

}  // namespace nbv
