#include "nbv/io/shared_errors_file.hpp"

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/core/persistence.hpp>
#include <sstream>
#include <utility>
#include <vector>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/rig_keys.hpp"
#include "nbv/io/yaml_reader.hpp"

namespace nbv {

namespace {

using Field = std::pair<const char*, double*>;

std::vector<Field> calibrationFields(CalibrationUncertainty& c) {
  return {{"baseline_rel", &c.baseline_rel},
          {"focal_rel", &c.focal_rel},
          {"principal_point_px", &c.principal_point_px},
          {"vertical_misalignment_px", &c.vertical_misalignment_px},
          {"horizontal_misalignment_px", &c.horizontal_misalignment_px},
          {"residual_distortion_px", &c.residual_distortion_px}};
}

std::vector<Field> odometryFields(OdometryUncertainty& o) {
  return {{"scale_drift", &o.scale_drift}, {"heading_drift_deg_per_m", &o.heading_drift_deg_per_m}};
}

std::string keyList(const std::vector<Field>& fields) {
  std::string s;
  for (const auto& f : fields) s += (s.empty() ? "" : ", ") + std::string(f.first);
  return s;
}

/// KEY=VALUE[,KEY=VALUE...] into `fields` (each named at most once, unnamed ones left as they
/// are). False with *why naming the item.
bool parseAssignments(const std::string& text, const std::vector<Field>& fields, std::string* why) {
  std::vector<std::string> seen;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto eq = item.find('=');
    const std::string key = item.substr(0, eq == std::string::npos ? item.size() : eq);
    if (eq == std::string::npos || key.empty()) {
      *why = "'" + item + "' is not KEY=VALUE (keys: " + keyList(fields) + ")";
      return false;
    }
    const Field* field = nullptr;
    for (const Field& f : fields)
      if (key == f.first) field = &f;
    if (!field) {
      *why = "unknown key '" + key + "' (keys: " + keyList(fields) + ")";
      return false;
    }
    for (const std::string& s : seen)
      if (s == key) {
        *why = "key '" + key + "' given twice";
        return false;
      }
    seen.push_back(key);
    const std::string value = item.substr(eq + 1);
    char* end = nullptr;
    const double v = value.empty() ? NAN : std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v)) {
      *why = "key '" + key + "': '" + value + "' is not a finite number";
      return false;
    }
    *field->second = v;
  }
  if (seen.empty()) {
    *why = "no KEY=VALUE given (keys: " + keyList(fields) + ")";
    return false;
  }
  return true;
}

bool odometryValid(const OdometryUncertainty& o, const std::string& prefix, std::string* why) {
  const struct {
    const char* key;
    double v, max;
  } fields[] = {{"scale_drift", o.scale_drift, 0.5},
                {"heading_drift_deg_per_m", o.heading_drift_deg_per_m, 90.0}};
  for (const auto& f : fields)
    if (!(std::isfinite(f.v) && f.v >= 0.0 && f.v <= f.max)) {
      std::ostringstream msg;
      msg << "key '" << prefix << f.key << "' must be a standard deviation in 0 .. " << f.max
          << ", got " << f.v;
      *why = msg.str();
      return false;
    }
  return true;
}

/// The map `key` of the YAML file `path`: false with *why naming the file.
bool readMapOf(const std::string& path, const std::string& key, YamlFile* out, std::string* why) {
  if (!std::ifstream(path).good()) {
    *why = path + ": cannot open file (nor is it none, a KEY=VALUE list or a preset)";
    return false;
  }
  auto y = readYamlFile(path, why);
  if (!y) return false;
  if (!yamlHas(y->root, key)) {
    *why = path + ": no '" + key + "' map";
    return false;
  }
  *out = std::move(*y);
  return true;
}

bool readOdometryMap(const YAML::Node& node, OdometryUncertainty* out, std::string* why) {
  if (!node.IsMap()) {
    *why = "key 'odometry_sd' must be a map (scale_drift, heading_drift_deg_per_m)";
    return false;
  }
  OdometryUncertainty o;
  auto fields = odometryFields(o);
  for (const auto& [key, field] : fields)
    if (!readFiniteKey(node, key, "odometry_sd.", field, why)) return false;
  for (const auto& kv : node) {
    std::string key = "?";
    yamlText(kv.first, &key);
    bool known = false;
    for (const auto& f : fields) known = known || key == f.first;
    if (!known) {
      *why = "unknown key 'odometry_sd." + key + "'";
      return false;
    }
  }
  if (!odometryValid(o, "odometry_sd.", why)) return false;
  *out = o;
  return true;
}

/// The text of --calibration-sd or --odometry-sd: none (or 0), `default` where there is one,
/// KEY=VALUE,... (checked by `valid`) or a file read by `load` (*file_error then true).
template <class T, class FieldsFn, class ValidFn, class LoadFn>
bool parseSdText(const std::string& text, const std::optional<T>& by_default, T* out,
                 std::string* why, bool* file_error, FieldsFn fields, ValidFn valid, LoadFn load) {
  std::string local;
  if (!why) why = &local;
  bool fe_local = false;
  if (!file_error) file_error = &fe_local;
  *file_error = false;
  if (text == "none" || text == "0") {
    *out = T{};
    return true;
  }
  if (by_default && text == "default") {
    *out = *by_default;
    return true;
  }
  if (text.empty()) {
    *why = by_default ? "empty (give none, default, KEY=VALUE,... or a file)"
                      : "empty (give none, KEY=VALUE,... or a file)";
    return false;
  }
  if (text.find('=') != std::string::npos) {
    T v;
    if (!parseAssignments(text, fields(v), why) || !valid(v, why)) return false;
    *out = v;
    return true;
  }
  *file_error = true;
  return load(text, out, why);
}

}  // namespace

bool parseCalibrationSdText(const std::string& text, CalibrationUncertainty* out, std::string* why,
                            bool* file_error) {
  const auto load = [](const std::string& path, CalibrationUncertainty* c, std::string* w) {
    YamlFile y;
    if (!readMapOf(path, "calibration_sd", &y, w)) return false;
    try {
      std::string bad;
      if (!readCalibrationSd(yamlChild(y.root, "calibration_sd"), c, &bad)) {
        *w = path + ": " + bad;
        return false;
      }
    } catch (const std::exception& e) {
      *w = path + ": corrupt YAML: " + e.what();
      return false;
    }
    return true;
  };
  return parseSdText<CalibrationUncertainty>(
      text, defaultCalibrationUncertainty(), out, why, file_error, calibrationFields,
      [](const CalibrationUncertainty& c, std::string* w) { return c.isValid("", w); }, load);
}

bool parseOdometrySdText(const std::string& text, OdometryUncertainty* out, std::string* why,
                         bool* file_error) {
  const auto load = [](const std::string& path, OdometryUncertainty* o, std::string* w) {
    const auto read = loadOdometrySd(path, w);
    if (read) *o = *read;
    return read.has_value();
  };
  return parseSdText<OdometryUncertainty>(
      text, std::nullopt, out, why, file_error, odometryFields,
      [](const OdometryUncertainty& o, std::string* w) { return odometryValid(o, "", w); }, load);
}

std::optional<OdometryUncertainty> loadOdometrySd(const std::string& path, std::string* why) {
  std::string local;
  if (!why) why = &local;
  YamlFile y;
  if (!readMapOf(path, "odometry_sd", &y, why)) return std::nullopt;
  try {
    OdometryUncertainty o;
    std::string bad;
    if (!readOdometryMap(yamlChild(y.root, "odometry_sd"), &o, &bad)) {
      *why = path + ": " + bad;
      return std::nullopt;
    }
    return o;
  } catch (const std::exception& e) {
    *why = path + ": corrupt YAML: " + e.what();
    return std::nullopt;
  }
}

bool saveCalibrationSd(const std::string& path, const CalibrationUncertainty& calibration,
                       std::string* why) {
  try {
    cv::FileStorage fs(
        ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    writeCalibrationSd(fs, calibration);
    return writeFileAtomic(path, fs.releaseAndGetString(), why);
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
}

bool saveOdometrySd(const std::string& path, const OdometryUncertainty& odometry,
                    std::string* why) {
  try {
    cv::FileStorage fs(
        ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
    OdometryUncertainty o = odometry;
    fs << "odometry_sd"
       << "{";
    for (const auto& [key, field] : odometryFields(o)) fs << key << *field;
    fs << "}";
    return writeFileAtomic(path, fs.releaseAndGetString(), why);
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
}

}  // namespace nbv
