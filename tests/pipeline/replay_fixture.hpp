// Helpers of the `nbv replay` tests (scratch folders and running the built nbv binary are
// nbv_test_support's): recordings made once per test process with `nbv run --record`,
// and small readers of the outputs (CSV tables, summary.json).
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/io/csv.hpp"
#include "nbv_test/run_nbv.hpp"
#include "nbv_test/temp_dir.hpp"

namespace nbv::replay_test {
namespace fs = std::filesystem;

/// Root of everything this test process writes: <tmp>/nbv_replay_<pid>, removed at exit.
inline const fs::path& replayRoot() {
  static const fs::path root = [] {
    fs::path p = fs::temp_directory_path() / ("nbv_replay_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
  }();
  return root;
}

/// Removes replayRoot() when the test program ends.
class ReplayCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("nbv_replay_" + std::to_string(::getpid())), ec);
  }
};

using test::CommandResult;
using test::readText;
using test::runNbv;
using test::TempDir;
using test::writeText;

/// A CSV file read whole: its header and rows (fields as text).
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    ADD_FAILURE() << "no column '" << name << "'";
    return 0;
  }
  double num(std::size_t row, const std::string& name) const {
    return std::stod(rows.at(row).at(static_cast<std::size_t>(col(name))));
  }
  const std::string& text(std::size_t row, const std::string& name) const {
    return rows.at(row).at(static_cast<std::size_t>(col(name)));
  }
};

inline Table readTable(const std::string& path) {
  Table t;
  std::string why;
  auto reader = csv::Reader::open(path, &why);
  if (!reader) {
    ADD_FAILURE() << why;
    return t;
  }
  csv::Row row;
  bool first = true;
  while (reader->next(&row)) {
    if (first)
      t.header = row.fields;
    else
      t.rows.push_back(row.fields);
    first = false;
  }
  return t;
}

inline nlohmann::json readJson(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    ADD_FAILURE() << path << ": missing";
    return nlohmann::json::object();
  }
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": " << e.what();
    return nlohmann::json::object();
  }
}

/// |a - b| within 1e-9 relative to their size (absolute 1e-12 near zero).
inline bool near9(double a, double b) {
  return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b)) + 1e-12;
}

}  // namespace nbv::replay_test
