// Helpers of the `nbv replay` tests: scratch folders, running the built nbv binary (exit code,
// stdout, stderr, peak memory), recordings made once per test process with `nbv run --record`,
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

extern char** environ;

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

/// A fresh folder per test, removed when the test ends.
class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "_" + info->name();
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = replayRoot() / name;
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  fs::path path_;
};

/// What a run of the binary left behind.
struct CommandResult {
  int exit_code = -1;  ///< the exit status, or 128 + signal
  std::string out, err;
  long max_rss_kb = 0;  ///< the child's peak resident memory (getrusage via wait4)
  std::string command;  ///< for messages
};

inline std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

inline void writeText(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path, std::ios::binary | std::ios::trunc) << text;
}

/// Runs NBV_BINARY with `args` (no shell), stdout and stderr captured to files in `dir`.
/// `no_asan_quarantine`: sets ASAN_OPTIONS=quarantine_size_mb=0 for the child, so that under
/// AddressSanitizer freed memory is reused and the peak RSS measures live memory.
inline CommandResult runNbv(const std::vector<std::string>& args, const fs::path& dir,
                            bool no_asan_quarantine = false) {
  static int counter = 0;
  const int n = counter++;
  const std::string out_path = (dir / ("cmd" + std::to_string(n) + ".stdout")).string();
  const std::string err_path = (dir / ("cmd" + std::to_string(n) + ".stderr")).string();
  CommandResult r;
  std::vector<std::string> argv_s{NBV_BINARY};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  for (const auto& a : argv_s) r.command += (r.command.empty() ? "" : " ") + a;
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s;
  std::string asan = "ASAN_OPTIONS=";
  for (char** e = environ; *e; ++e) {
    const std::string kv = *e;
    if (kv.rfind("ASAN_OPTIONS=", 0) == 0)
      asan = kv + ":";
    else
      env_s.push_back(kv);
  }
  if (no_asan_quarantine) asan += "quarantine_size_mb=0:";
  if (asan != "ASAN_OPTIONS=") env_s.push_back(asan.substr(0, asan.size() - 1));
  std::vector<char*> envp;
  for (auto& e : env_s) envp.push_back(e.data());
  envp.push_back(nullptr);

  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fo = ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = ::open(err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fo < 0 || fe < 0) ::_exit(126);
    ::dup2(fo, 1);
    ::dup2(fe, 2);
    ::execve(argv[0], argv.data(), envp.data());
    ::_exit(127);
  }
  if (pid < 0) {
    r.err = "fork failed";
    return r;
  }
  int status = 0;
  struct rusage ru {};
  if (::wait4(pid, &status, 0, &ru) == pid) {
    r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    r.max_rss_kb = ru.ru_maxrss;
  }
  r.out = readText(out_path);
  r.err = readText(err_path);
  return r;
}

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
