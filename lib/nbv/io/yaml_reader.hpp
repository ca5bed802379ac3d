// The one YAML reader of nbv: every YAML file nbv reads (rig files, scenes, noise files, other
// tools' calibration files) goes through readYamlFile, which parses with yaml-cpp behind
//   1. a normalization of OpenCV FileStorage's dialect (normalizeOpenCvYaml): the "%YAML:1.0"
//      first line, which is no valid YAML directive, and "key:[" / "key:{" without a space, as
//      FileStorage reads it (e.g. ORB-SLAM2's settings files); "!!opencv-matrix" is an ordinary
//      tag to yaml-cpp, its map (rows, cols, dt, data) stays a map;
//   2. the limits, checked on yaml-cpp's event stream before any tree is built: size, one
//      document, nesting depth (yaml-cpp recurses once per level), values per file (aliases
//      counted as what they stand for: yaml-cpp shares an aliased node, so its tree is small but a
//      walk of an alias bomb is exponential), scalar length, keys that are non-empty unique
//      scalars, no alias to an enclosing node (yaml-cpp would build a cycle);
//   3. checks of the tree: the document is a map, every matrix map (tagged !!opencv-matrix, or with
//      rows, cols and data) holds rows x cols x channels numbers.
// Every refusal names the file and, where it has one, the line: "<path>:<line>: <problem>".
// OpenCV FileStorage stays nbv's writer (its files read back through this reader).
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <opencv2/core.hpp>
#include <optional>
#include <string>

namespace nbv {

/// Largest YAML file nbv reads (bytes).
constexpr std::size_t kMaxYamlBytes = 8u << 20;
/// Deepest nesting of maps and sequences.
constexpr int kMaxYamlDepth = 32;
/// Most values of a file (aliases count as the values they stand for).
constexpr std::size_t kMaxYamlValues = 1u << 18;
/// Longest scalar (characters).
constexpr std::size_t kMaxYamlScalar = 1024;

/// A parsed YAML file: its name (for messages) and its root, a map.
struct YamlFile {
  std::string path;
  YAML::Node root;
};

/// OpenCV FileStorage's YAML dialect as YAML 1.2, line for line (line numbers are kept): a first
/// line "%YAML:<version>" becomes empty, and a ':' right after a key and right before '[' or '{'
/// (outside quotes and comments) gets a space after it.
std::string normalizeOpenCvYaml(std::string text);

/// Parses `text` (the content of `name`, used in messages) within the limits above. std::nullopt
/// with *why = "<name>[:<line>]: <problem>" otherwise; never throws. `kind` names the file in the
/// size message ("rig file", "scene file", ...).
std::optional<YamlFile> parseYaml(const std::string& text, const std::string& name,
                                  std::string* why, const std::string& kind = "YAML file");

/// The bytes of the file `path`, at most max_bytes; std::nullopt with *why = "<path>: cannot
/// open" (or too large for a `kind`, or a read error) otherwise.
std::optional<std::string> readBoundedText(const std::string& path, std::size_t max_bytes,
                                           const std::string& kind, std::string* why);

/// Reads the file `path` (at most kMaxYamlBytes) and parses it with parseYaml.
std::optional<YamlFile> readYamlFile(const std::string& path, std::string* why,
                                     const std::string& kind = "YAML file");

/// map[key] when `map` is a map holding `key`; an undefined node otherwise (never throws).
YAML::Node yamlChild(const YAML::Node& map, const std::string& key);

/// True when `map` is a map holding `key` with a non-null value.
bool yamlHas(const YAML::Node& map, const std::string& key);

/// *out = the number a plain scalar holds (YAML's .inf and .nan included); false for anything
/// else (a quoted string, a map, a sequence, an undefined node).
bool yamlNumber(const YAML::Node& node, double* out);

/// *out = the text of a scalar (plain or quoted); false for anything else.
bool yamlText(const YAML::Node& node, std::string* out);

/// True for a scalar that is a string rather than a number (quoted, or plain and not a number),
/// as OpenCV FileStorage tells them apart.
bool yamlIsString(const YAML::Node& node);

/// *out = a matrix map (rows, cols, dt, data; as OpenCV writes !!opencv-matrix) as a cv::Mat of
/// the depth and channels dt names (d when there is no dt). False when `node` is no such map.
bool yamlMatrix(const YAML::Node& node, cv::Mat* out);

/// *out = v when v is an integer within [lo, hi]; false (and *out untouched) otherwise, so a
/// double from a file is never cast to int unchecked.
bool toIntChecked(double v, int lo, int hi, int* out);

}  // namespace nbv
