// The repository's data/ folder, for tests (NBV_DATA_DIR is defined for every test group).
#pragma once

#include <string>

namespace nbv::test {

/// data/<rel> of the source tree.
inline std::string dataPath(const std::string& rel) {
  return std::string(NBV_DATA_DIR) + "/" + rel;
}
/// The paper's set-up, data/scenes/default.yaml.
inline std::string defaultScenePath() {
  return dataPath("scenes/default.yaml");
}

}  // namespace nbv::test
