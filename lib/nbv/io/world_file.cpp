#include "nbv/io/world_file.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "nbv/io/yaml_reader.hpp"

namespace nbv {
namespace {

/// One key of a section and the value of a World it sets.
struct Field {
  const char* section;
  const char* key;
  double* value;
};

std::vector<Field> fields(World& w) {
  CalibrationErrors& c = w.calibration;
  OdometryErrors& o = w.odometry;
  SensorModel& s = w.sensor;
  return {{"calibration", "baseline_rel_sd", &c.baseline_rel_sd},
          {"calibration", "focal_rel_sd", &c.focal_rel_sd},
          {"calibration", "principal_point_sd_px", &c.principal_point_sd_px},
          {"calibration", "vertical_misalignment_sd_px", &c.vertical_misalignment_sd_px},
          {"calibration", "horizontal_misalignment_sd_px", &c.horizontal_misalignment_sd_px},
          {"calibration", "residual_distortion_sd_px", &c.residual_distortion_sd_px},
          {"odometry", "translation_rel_sd", &o.translation_rel_sd},
          {"odometry", "heading_sd_deg_per_m", &o.heading_sd_deg_per_m},
          {"odometry", "turn_rel_sd", &o.turn_rel_sd},
          {"odometry", "scale_drift_sd", &o.scale_drift_sd},
          {"odometry", "heading_drift_sd_deg_per_m", &o.heading_drift_sd_deg_per_m},
          {"sensor", "exposure_gain", &s.exposure_gain},
          {"sensor", "shot_noise_dn2_per_dn", &s.shot_noise_dn2_per_dn},
          {"sensor", "read_noise_sd_dn", &s.read_noise_sd_dn},
          {"sensor", "defocus_sigma_px", &s.defocus_sigma_px}};
}

constexpr const char* kSections[] = {"calibration", "odometry", "sensor"};

std::string lineOf(const YAML::Node& n) {
  return n.Mark().line >= 0 ? ":" + std::to_string(n.Mark().line + 1) : "";
}

/// The largest seed a file holds exactly (a YAML number is read as a double).
constexpr double kMaxSeed = 9007199254740992.0;  // 2^53

}  // namespace

std::optional<World> loadWorld(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& where, const std::string& m) -> std::optional<World> {
    if (why) *why = path + where + ": " + m;
    return std::nullopt;
  };
  if (!std::ifstream(path).good()) return fail("", "cannot be read");
  try {
    const auto y = readYamlFile(path, why, "world file");
    if (!y) return std::nullopt;
    const YAML::Node& root = y->root;
    std::set<std::string> top{"name", "base", "seed"};
    for (const char* s : kSections) top.insert(s);
    for (const auto& kv : root) {
      std::string k;
      if (!yamlText(kv.first, &k) || !top.count(k))
        return fail(lineOf(kv.first), "unknown key " + kv.first.Scalar() +
                                          " (a world file holds name, base, seed, calibration, "
                                          "odometry, sensor)");
    }
    World w;
    bool has_base = false;
    if (yamlHas(root, "base")) {
      std::string base;
      if (!yamlText(root["base"], &base)) return fail(lineOf(root["base"]), "base must be a name");
      const auto p = World::preset(base);
      if (!p) return fail(lineOf(root["base"]), "unknown preset " + base + " in base");
      w = *p;
      has_base = true;
    }
    if (!yamlText(yamlChild(root, "name"), &w.name) || w.name.empty())
      return fail("", "missing key name (the world's name, recorded in the outputs)");
    if (yamlHas(root, "seed") || !has_base) {
      double seed = 0;
      if (!yamlNumber(yamlChild(root, "seed"), &seed))
        return fail("", "missing or non-numeric key seed");
      if (!(seed >= 0 && seed <= kMaxSeed && std::floor(seed) == seed))
        return fail(lineOf(root["seed"]), "seed must be an integer in [0, 2^53], got " +
                                              yamlChild(root, "seed").Scalar());
      w.seed = static_cast<std::uint64_t>(seed);
    }
    std::vector<Field> fs = fields(w);
    for (const char* section : kSections) {
      const YAML::Node node = yamlChild(root, section);
      if (!node.IsDefined() || node.IsNull()) {
        if (has_base) continue;
        return fail("", std::string("missing map ") + section);
      }
      if (!node.IsMap()) return fail(lineOf(node), std::string(section) + " must be a map");
      for (const auto& kv : node) {
        bool known = false;
        for (const Field& f : fs)
          known = known || (f.section == std::string(section) && kv.first.Scalar() == f.key);
        if (!known)
          return fail(lineOf(kv.first),
                      std::string("unknown key ") + section + "." + kv.first.Scalar());
      }
      for (const Field& f : fs) {
        if (f.section != std::string(section)) continue;
        const YAML::Node v = yamlChild(node, f.key);
        if (!v.IsDefined() && has_base) continue;
        if (!yamlNumber(v, f.value))
          return fail(v.IsDefined() ? lineOf(v) : lineOf(node),
                      std::string("missing or non-numeric key ") + section + "." + f.key);
      }
    }
    std::string bad;
    if (!w.isValid(&bad)) return fail("", bad);
    return w;
  } catch (const std::exception& e) {
    return fail("", std::string("not a valid world file: ") + e.what());
  }
}

std::optional<World> resolveWorld(const std::string& spec, std::string* why) {
  if (auto p = World::preset(spec)) return p;
  std::ifstream probe(spec);
  if (!probe.good()) {
    if (why) {
      std::string names;
      for (const std::string& n : World::presetNames()) names += (names.empty() ? "" : ", ") + n;
      *why = spec + ": neither a preset (" + names + ") nor a readable world file";
    }
    return std::nullopt;
  }
  return loadWorld(spec, why);
}

bool saveWorld(const std::string& path, const World& world, std::string* why) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      if (why) *why = path + ": cannot be written";
      return false;
    }
    fs.writeComment("nbv world (lib/doc/world.md): the error sources of the loop's world");
    fs << "name" << world.name;
    // FileStorage writes int, not 64-bit integers: a larger seed as a double (exact to 2^53).
    if (world.seed <= static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
      fs << "seed" << static_cast<int>(world.seed);
    else
      fs << "seed" << static_cast<double>(world.seed);
    World w = world;
    const std::vector<Field> f = fields(w);
    for (const char* section : kSections) {
      fs << section << "{";
      for (const Field& x : f)
        if (x.section == std::string(section)) fs << x.key << *x.value;
      fs << "}";
    }
    fs.release();
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
  return true;
}

nlohmann::json worldJson(const World& world) {
  nlohmann::json j{{"name", world.name}, {"seed", world.seed}};
  World w = world;
  for (const Field& f : fields(w)) j[f.section][f.key] = *f.value;
  return j;
}

std::optional<World> worldFromJson(const nlohmann::json& j, std::string* why) {
  auto fail = [&](const std::string& m) -> std::optional<World> {
    if (why) *why = "error_world: " + m;
    return std::nullopt;
  };
  if (!j.is_object()) return fail("not an object");
  World w;
  if (!j.contains("name") || !j["name"].is_string() || j["name"].get<std::string>().empty())
    return fail("missing name");
  w.name = j["name"].get<std::string>();
  if (!j.contains("seed") || !j["seed"].is_number_unsigned()) return fail("missing or bad seed");
  w.seed = j["seed"].get<std::uint64_t>();
  for (const Field& f : fields(w)) {
    if (!j.contains(f.section) || !j[f.section].is_object() || !j[f.section].contains(f.key) ||
        !j[f.section][f.key].is_number())
      return fail(std::string("missing or non-numeric ") + f.section + "." + f.key);
    *f.value = j[f.section][f.key].get<double>();
  }
  std::string bad;
  if (!w.isValid(&bad)) return fail(bad);
  return w;
}

nlohmann::json realizationJson(const WorldRealization& r) {
  const StereoRig& t = r.truth;
  return {{"true_rig",
           {{"baseline_m", t.baseline_m},
            {"focal_px", t.focal_px},
            {"cx", t.cx},
            {"cy", t.cy},
            {"right_pitch_rad", r.rig.right_pitch_rad},
            {"right_yaw_rad", r.rig.right_yaw_rad},
            {"vertical_misalignment_px", r.rig.right_pitch_rad * t.focal_px},
            {"horizontal_misalignment_px", r.rig.right_yaw_rad * t.focal_px},
            {"k1", r.rig.k1},
            {"corner_distortion_px", cornerDisplacementPx(t, r.rig.k1)}}},
          {"believed_rig",
           {{"baseline_m", r.believed.baseline_m},
            {"focal_px", r.believed.focal_px},
            {"cx", r.believed.cx},
            {"cy", r.believed.cy}}},
          {"odometry",
           {{"scale_drift", r.scale_drift},
            {"heading_drift_deg_per_m", r.heading_drift_rad_per_m * 180.0 / kPi}}}};
}

}  // namespace nbv
