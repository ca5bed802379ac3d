// World files (lib/CONVENTIONS.md, "World files"): the error sources of a loop's world
// (nbv/sim/world.hpp, lib/doc/world.md) as YAML, read through the one YAML reader, written with
// OpenCV FileStorage; their record in summary.json and the study's raw files.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "nbv/sim/world.hpp"

namespace nbv {

/// Reads a world file. Every key of the three sections is required unless `base` names a preset,
/// whose values then fill the keys left out; unknown keys are refused. std::nullopt with
/// *why = "<path>[:<line>]: <problem>" (naming the key) otherwise.
std::optional<World> loadWorld(const std::string& path, std::string* why);

/// `spec` is a preset's name ("ideal", "realistic") or a world file.
std::optional<World> resolveWorld(const std::string& spec, std::string* why);

/// Writes every key (no base), so the file reads back to `world` exactly.
bool saveWorld(const std::string& path, const World& world, std::string* why);

/// The world's description: {name, seed, calibration{...}, odometry{...}, sensor{...}} with the
/// keys of the world file.
nlohmann::json worldJson(const World& world);
/// The inverse of worldJson (a study's parameters read back by a merge): every key required,
/// the world valid; std::nullopt with *why naming the key otherwise.
std::optional<World> worldFromJson(const nlohmann::json& j, std::string* why);
/// One scene's draw: the true rig and its errors, the odometry's drift.
nlohmann::json realizationJson(const WorldRealization& realization);

}  // namespace nbv
