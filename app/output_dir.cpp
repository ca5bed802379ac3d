#include "output_dir.hpp"

#include <fnmatch.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace nbv::app {
namespace fs = std::filesystem;

bool outputHoldsInput(const std::string& option, const std::string& out,
                      const std::vector<std::string>& inputs, std::string* why) {
  std::error_code ec;
  const fs::path o = fs::weakly_canonical(fs::absolute(out, ec), ec);
  for (const std::string& in : inputs) {
    const fs::path i = fs::weakly_canonical(fs::absolute(in, ec), ec);
    // `in` equals `out` or lies inside it: --force would clean the folder the input lives in.
    const auto rel = i.lexically_relative(o);
    if (!rel.empty() && *rel.begin() != "..") {
      *why = option + " " + out + ": is (or holds) the input " + in +
             "; write the output to another folder";
      return true;
    }
  }
  return false;
}

std::string newOutputDir(const std::string& prefix) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream base;
  base << "out/" << prefix << "-" << std::put_time(&tm, "%Y%m%d-%H%M%S");
  std::string dir = base.str();
  for (int i = 2; fs::exists(dir); ++i) dir = base.str() + "-" + std::to_string(i);
  return dir;
}

bool ensureWritableDir(const std::string& dir, std::string* why) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    *why = dir + ": exists and is not a folder (give a folder for the outputs)";
    return false;
  }
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    *why = dir + ": cannot create the output folder" + (ec ? " (" + ec.message() + ")" : "");
    return false;
  }
  const fs::path probe = fs::path(dir) / ".nbv-write-test";
  { std::ofstream f(probe); }
  if (!fs::exists(probe)) {
    *why = dir + ": the output folder is not writable";
    return false;
  }
  fs::remove(probe, ec);
  return true;
}

const std::vector<std::string> kSessionOutputs{"observations.csv", "trajectory.csv", "summary.json",
                                               "world_trajectory.csv", "frames/[0-9]*.png"};
const std::vector<std::string> kRecordOutputs{"rig.yaml",   "poses.csv",       "targets.csv",
                                              "noise.yaml", "left/[0-9]*.png", "right/[0-9]*.png"};
const std::vector<std::string> kStudyOutputs{
    "error_vs_distance.csv", "summary.json",      "trajectories.csv",
    "snapshots.csv",         "snapshot_sets.csv", "estimates.csv",
    "fig[0-9]*_*.png",       "trials/*.csv",      "trials/study.json"};
const std::vector<std::string> kRenderBoardOutputs{"left_[0-9]*.png", "right_[0-9]*.png",
                                                   "truth_rig.yaml"};
const std::vector<std::string> kRenderOutputs{"left.png", "right.png"};

int prepareOutputDir(const std::string& option, const std::string& dir, bool force,
                     const std::vector<std::string>& nbv_outputs, std::string* why) {
  std::error_code ec;
  if (fs::is_directory(dir, ec) && !fs::is_empty(dir, ec)) {
    if (!force) {
      *why = option + " " + dir +
             ": the folder exists and is not empty (--force replaces nbv's outputs there)";
      return 2;
    }
    // Only nbv's own file names, never other files; then the folders of them left empty.
    std::vector<fs::path> files, dirs;
    for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
         it.increment(ec)) {
      const std::string rel = it->path().lexically_relative(dir).generic_string();
      if (it->is_directory(ec)) {
        dirs.push_back(it->path());
        continue;
      }
      for (const std::string& pattern : nbv_outputs)
        if (fnmatch(pattern.c_str(), rel.c_str(), FNM_PATHNAME) == 0) {
          files.push_back(it->path());
          break;
        }
    }
    for (const fs::path& f : files)
      if (!fs::remove(f, ec) && ec) {
        *why = f.string() + ": cannot remove (" + ec.message() + ")";
        return 1;
      }
    for (auto d = dirs.rbegin(); d != dirs.rend(); ++d)
      for (const std::string& pattern : nbv_outputs) {
        const std::string rel = d->lexically_relative(dir).generic_string();
        if (pattern.rfind(rel + "/", 0) == 0 && fs::is_empty(*d, ec)) {
          fs::remove(*d, ec);
          break;
        }
      }
  }
  return ensureWritableDir(dir, why) ? 0 : 1;
}

}  // namespace nbv::app
