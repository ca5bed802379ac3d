// Helpers for end-to-end tests that run the built `nbv` executable (nbv_test_support).
#pragma once

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

namespace nbv::testing {

using test::CommandResult;
using test::readText;
using test::runNbv;
using test::spawnNbv;
using test::TempDir;

/// A JSON file, parsed (throws on a parse error: the test fails naming it).
inline nlohmann::json readJson(const std::string& path) {
  return nlohmann::json::parse(readText(path));
}

/// Whether the file starts with the PNG signature.
inline bool isPng(const std::string& path) {
  return readText(path).rfind("\x89PNG\r\n\x1a\n", 0) == 0;
}

/// The rows of CSV text (header first), split at commas; a trailing comma ends in an empty field.
inline std::vector<std::vector<std::string>> csvRowsOf(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> f;
    std::istringstream ls(line);
    for (std::string v; std::getline(ls, v, ',');) f.push_back(v);
    if (!line.empty() && line.back() == ',') f.push_back("");
    rows.push_back(f);
  }
  return rows;
}

/// The rows of a CSV file.
inline std::vector<std::vector<std::string>> csvRows(const std::string& path) {
  return csvRowsOf(readText(path));
}

/// Every file `nbv study` writes except timing.json (wall times).
inline const char* const kStudyFiles[] = {
    "error_vs_frames.csv", "error_vs_distance.csv",   "per_scene.csv",
    "summary.json",        "fig_error_vs_frames.png", "fig_error_vs_distance.png",
    "raw/study.json",      "raw/scenes.csv",          "raw/runs.csv",
    "raw/frames.csv"};

}  // namespace nbv::testing
