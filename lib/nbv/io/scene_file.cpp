#include "nbv/io/scene_file.hpp"

#include "nbv/io/rig_keys.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <opencv2/core.hpp>
#include <set>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/yaml_reader.hpp"

namespace nbv {
namespace {

/// Optional numeric key: keeps *out when absent, fails when present but not a number.
bool readOptional(const YAML::Node& node, const char* key, const std::string& where, double* out,
                  std::string* err) {
  if (!yamlChild(node, key).IsDefined()) return true;
  return readFiniteKey(node, key, where, out, err);
}

// The string `key` of `root` into *out when present; false with *err when it is no string.
bool readOptionalString(const YAML::Node& root, const char* key, std::string* out,
                        std::string* err) {
  const YAML::Node n = yamlChild(root, key);
  if (!n.IsDefined()) return true;
  if (!yamlIsString(n)) {
    *err = std::string("key '") + key + "' must be a string";
    return false;
  }
  return yamlText(n, out);
}

bool readRigInline(const YAML::Node& n, StereoRig* rig, std::string* err) {
  if (!readRigKeys(n, "rig.", rig, err)) return false;
  std::string bad;
  if (!checkPlausibleRig(*rig, &bad)) {
    *err = "rig: " + bad;
    return false;
  }
  return true;
}

// name, family, camera height, ground seed and background: the scene's scalars.
bool readSceneSettings(const YAML::Node& root, Scene* s, std::string* err) {
  auto fail = [&](const std::string& what) {
    *err = what;
    return false;
  };
  if (!readOptionalString(root, "name", &s->name, err) ||
      !readOptionalString(root, "family", &s->family, err))
    return false;
  if (tagFamilyCodes(s->family) == 0)
    return fail("family '" + s->family +
                "' is not an AprilTag family (tag36h11, tag36h10, tag25h9, tag16h5, "
                "tagCircle21h7, tagCircle49h12, tagCustom48h12, tagStandard41h12, "
                "tagStandard52h13)");
  double seed = s->ground_seed, border_bits = s->border_bits;
  if (!readOptional(root, "border_bits", "", &border_bits, err)) return false;
  // The family and border together are checked where the tags are drawn or detected.
  if (!toIntChecked(border_bits, 1, 2, &s->border_bits))
    return fail("border_bits must be 1 or 2, got " + std::to_string(border_bits));
  if (!readOptional(root, "camera_height_m", "", &s->camera_height_m, err) ||
      !readOptional(root, "ground_seed", "", &seed, err) ||
      !readOptional(root, "background_gray", "", &s->background_gray, err))
    return false;
  if (!toIntChecked(seed, std::numeric_limits<int>::min(), std::numeric_limits<int>::max(),
                    &s->ground_seed))
    return fail("ground_seed must be an integer in the range of int");
  if (!(s->camera_height_m > 0.0)) return fail("camera_height_m must be > 0");
  if (!(s->background_gray >= 0.0 && s->background_gray <= 1.0))
    return fail("background_gray must lie in [0, 1]");
  return true;
}

// Rig: inline map `rig:` or `rig_file:` relative to the scene file; the default rig otherwise.
bool readSceneRig(const YAML::Node& root, const std::string& path, StereoRig* rig,
                  std::string* err) {
  auto fail = [&](const std::string& what) {
    *err = what;
    return false;
  };
  const YAML::Node inline_rig = yamlChild(root, "rig"), rig_file = yamlChild(root, "rig_file");
  if (inline_rig.IsDefined() && rig_file.IsDefined())
    return fail("give either 'rig' or 'rig_file', not both");
  if (inline_rig.IsDefined()) {
    if (!inline_rig.IsMap()) return fail("key 'rig' must be a map");
    return readRigInline(inline_rig, rig, err);
  }
  if (rig_file.IsDefined()) {
    std::string file;
    if (!readOptionalString(root, "rig_file", &file, err)) return false;
    std::filesystem::path rp = file;
    if (rp.is_relative()) rp = std::filesystem::path(path).parent_path() / rp;
    std::string rig_why;
    auto rf = loadRigFile(rp.string(), &rig_why);
    if (!rf) return fail("rig_file: " + rig_why);
    *rig = rf->rig;
  }
  return true;
}

bool readSceneStart(const YAML::Node& root, Pose2* pose, std::string* err) {
  const YAML::Node start = yamlChild(root, "start");
  if (!start.IsMap()) {
    *err = "missing map 'start' (x, y, theta)";
    return false;
  }
  double sx = 0, sy = 0, sth = 0;
  if (!readFiniteKey(start, "x", "start.", &sx, err) ||
      !readFiniteKey(start, "y", "start.", &sy, err) ||
      !readFiniteKey(start, "theta", "start.", &sth, err))
    return false;
  pose->r = Vec2(sx, sy);
  pose->theta = wrapAngle(sth);
  return true;
}

// tags[k] of the file; `where` is "tags[k].", `ids` the ids seen so far (this one is added) and
// a missing yaw faces the camera's start.
bool readSceneTag(const YAML::Node& t, const std::string& where, double default_size,
                  const Pose2& start, std::set<int>* ids, SceneTag* tag, std::string* err) {
  auto fail = [&](const std::string& what) {
    *err = what;
    return false;
  };
  if (!t.IsMap()) return fail("'" + where.substr(0, where.size() - 1) + "' must be a map");
  double id = 0, x = 0, y = 0;
  tag->size_m = default_size;
  if (!readFiniteKey(t, "id", where, &id, err) || !readFiniteKey(t, "x", where, &x, err) ||
      !readFiniteKey(t, "y", where, &y, err) ||
      !readOptional(t, "size_m", where, &tag->size_m, err))
    return false;
  if (!toIntChecked(id, 0, std::numeric_limits<int>::max(), &tag->id))
    return fail("key '" + where + "id' must be an integer >= 0");
  if (!ids->insert(tag->id).second)
    return fail("tag id " + std::to_string(tag->id) + " appears twice (" + where + "id)");
  if (!(tag->size_m > 0.0)) return fail("key '" + where + "size_m' must be > 0");
  tag->position = Vec2(x, y);
  tag->yaw = facingYaw(tag->position, start.r);
  if (!readOptional(t, "yaw", where, &tag->yaw, err)) return false;
  tag->yaw = wrapAngle(tag->yaw);
  return true;
}

bool readSceneTags(const YAML::Node& root, Scene* s, std::string* err) {
  double default_size = SceneTag{}.size_m;
  if (!readOptional(root, "tag_size_m", "", &default_size, err)) return false;
  if (!(default_size > 0.0)) {
    *err = "key 'tag_size_m' must be > 0";
    return false;
  }
  const YAML::Node tags = yamlChild(root, "tags");
  if (!tags.IsSequence()) {
    *err = "missing sequence 'tags'";
    return false;
  }
  if (tags.size() > static_cast<std::size_t>(kMaxSceneTags)) {
    *err = "'tags' has " + std::to_string(tags.size()) + " tags, more than the " +
           std::to_string(kMaxSceneTags) + " a scene may hold (the renderer's memory)";
    return false;
  }
  const int codes = tagFamilyCodes(s->family);
  std::set<int> ids;
  int k = 0;
  for (auto it = tags.begin(); it != tags.end(); ++it, ++k) {
    const std::string where = "tags[" + std::to_string(k) + "].";
    SceneTag tag;
    if (!readSceneTag(*it, where, default_size, s->start, &ids, &tag, err)) return false;
    if (tag.id >= codes) {
      *err = "key '" + where + "id' is " + std::to_string(tag.id) + ", outside family " +
             s->family + " (ids 0.." + std::to_string(codes - 1) + ")";
      return false;
    }
    s->tags.push_back(tag);
  }
  return true;
}

}  // namespace

std::optional<Scene> loadScene(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<Scene> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  if (!std::ifstream(path).good()) return fail("cannot open scene file");
  try {
    const auto y = readYamlFile(path, why, "scene file");
    if (!y) return std::nullopt;
    Scene s;
    const YAML::Node& root = y->root;
    std::string err;
    if (!readSceneSettings(root, &s, &err) || !readSceneRig(root, path, &s.rig, &err) ||
        !readSceneStart(root, &s.start, &err) || !readSceneTags(root, &s, &err))
      return fail(err);
    return s;
  } catch (const std::exception& e) {
    return fail(std::string("corrupt YAML: ") + e.what());
  }
}

bool saveScene(const std::string& path, const Scene& s, std::string* why) {
  try {
    cv::FileStorage fs(
        ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    fs << "name" << s.name << "family" << s.family;
    if (s.border_bits != 1) fs << "border_bits" << s.border_bits;
    fs << "camera_height_m" << s.camera_height_m << "ground_seed" << s.ground_seed;
    fs << "background_gray" << s.background_gray;
    fs << "start"
       << "{"
       << "x" << s.start.r.x() << "y" << s.start.r.y() << "theta" << s.start.theta << "}";
    const StereoRig& r = s.rig;
    fs << "rig"
       << "{";
    writeRigKeys(fs, r);
    fs << "}";
    fs << "tags"
       << "[";
    for (const SceneTag& t : s.tags)
      fs << "{:"
         << "id" << t.id << "x" << t.position.x() << "y" << t.position.y() << "size_m" << t.size_m
         << "yaw" << t.yaw << "}";
    fs << "]";
    return writeFileAtomic(path, fs.releaseAndGetString(), why);
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": cannot write: " + e.what();
    return false;
  }
}

}  // namespace nbv
