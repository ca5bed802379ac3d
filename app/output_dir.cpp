#include "output_dir.hpp"

#include <fcntl.h>
#include <fnmatch.h>
#include <stdlib.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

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
  // A probe of a unique new name (O_EXCL: never an existing file, never through a symlink).
  std::string probe = (fs::path(dir) / ".nbv-write-test-XXXXXX").string();
  const int fd = ::mkstemp(probe.data());
  if (fd < 0) {
    *why = dir + ": the output folder is not writable (" + std::strerror(errno) + ")";
    return false;
  }
  ::close(fd);
  ::unlink(probe.c_str());
  return true;
}

int removeNbvOutputs(const std::string& dir, const std::vector<std::string>& nbv_outputs,
                     std::string* why) {
  std::error_code ec;
  // Only nbv's own file names, never other files; then the folders of them left empty.
  std::vector<fs::path> files, dirs;
  for (auto it = fs::recursive_directory_iterator(dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    const std::string rel = it->path().lexically_relative(dir).generic_string();
    if (it->is_directory(ec) && !it->is_symlink(ec)) {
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
  return 0;
}

OutputFolder::~OutputFolder() {
  discard();
}

void OutputFolder::unlock() {
  if (lock_fd_ < 0) return;
  ::unlink(lock_path_.c_str());  // while still held: a waiting writer re-checks the inode
  ::close(lock_fd_);
  lock_fd_ = -1;
}

void OutputFolder::discard() {
  if (!tmp_.empty()) {
    std::error_code ec;
    fs::remove_all(tmp_, ec);
    tmp_.clear();
  }
  unlock();
}

int OutputFolder::open(const std::string& option, const std::string& dir, bool force,
                       const std::vector<std::string>& nbv_outputs, std::string* why) {
  discard();
  outputs_ = nbv_outputs;
  if (dir.empty()) {
    *why = option + ": empty folder name";
    return 2;
  }
  std::error_code ec;
  // The folder itself may be a symlink to a folder (its target is then written); the lock and
  // the temporary are created next to that target.
  fs::path d = fs::absolute(dir, ec);
  if (fs::is_symlink(d, ec)) d = fs::canonical(d, ec);
  d = d.lexically_normal();
  if (!d.has_filename()) d = d.parent_path();
  if (d.filename() == "." || d.filename() == ".." || d == d.root_path())
    d = fs::weakly_canonical(d, ec);
  if (fs::exists(d, ec) && !fs::is_directory(d, ec)) {
    *why = option + " " + dir + ": exists and is not a folder (give a folder for the outputs)";
    return 1;
  }
  const fs::path parent = d.parent_path();
  fs::create_directories(parent, ec);
  if (!fs::is_directory(parent, ec)) {
    *why = option + " " + dir + ": cannot create the folder it goes in (" + parent.string() + ")";
    return 1;
  }
  const std::string name = d.filename().string();
  lock_path_ = (parent / ("." + name + ".nbv-lock")).string();
  for (int attempt = 0; attempt < 100 && lock_fd_ < 0; ++attempt) {
    const int fd =
        ::open(lock_path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);  // NOLINT
    if (fd < 0) {
      *why = option + " " + dir + ": cannot create the lock file " + lock_path_ + " (" +
             std::strerror(errno) + ")";
      return 1;
    }
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char pid[32] = {};
      const ssize_t n = ::pread(fd, pid, sizeof pid - 1, 0);
      ::close(fd);
      std::string holder = n > 0 ? std::string(pid, static_cast<std::size_t>(n)) : "";
      while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
      *why = option + " " + dir + ": another nbv" +
             (holder.empty() ? std::string() : " (pid " + holder + ")") +
             " is writing this folder; wait for it to end or give another folder";
      return 1;
    }
    // The holder before us may have removed the lock file after we opened it: lock the file
    // that is there now.
    struct stat held {
    }, now{};
    if (::fstat(fd, &held) != 0 || ::lstat(lock_path_.c_str(), &now) != 0 ||
        held.st_ino != now.st_ino || held.st_dev != now.st_dev) {
      ::close(fd);
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) == 0) {
      const ssize_t written = ::pwrite(fd, pid.data(), pid.size(), 0);
      (void)written;
    }
    lock_fd_ = fd;
  }
  if (lock_fd_ < 0) {
    *why = option + " " + dir + ": cannot lock the folder (" + lock_path_ + ")";
    return 1;
  }
  dir_ = d.string();
  given_ = dir;
  if (fs::is_directory(d, ec) && !fs::is_empty(d, ec) && !force) {
    *why = option + " " + dir +
           ": the folder exists and is not empty (--force replaces nbv's outputs there)";
    unlock();
    return 2;
  }
  std::string tmpl = (parent / ("." + name + ".tmp-XXXXXX")).string();
  if (!::mkdtemp(tmpl.data())) {
    *why = option + " " + dir + ": cannot create the output folder (" + std::strerror(errno) + ")";
    unlock();
    return 1;
  }
  // mkdtemp makes it 0700: the folder gets the mode a plain mkdir would give it.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tmpl.c_str(), static_cast<mode_t>(0777 & ~mask));
  tmp_ = tmpl;
  return 0;
}

std::string OutputFolder::named(std::string message) const {
  if (tmp_.empty()) return message;
  for (std::size_t at = message.find(tmp_); at != std::string::npos;
       at = message.find(tmp_, at + given_.size()))
    message.replace(at, tmp_.size(), given_);
  return message;
}

bool OutputFolder::commit(std::string* why) {
  if (tmp_.empty()) {
    *why = dir_ + ": no output folder to commit";
    return false;
  }
  std::error_code ec;
  const fs::path d(dir_), t(tmp_);
  if (fs::is_directory(d, ec) && fs::is_empty(d, ec)) fs::remove(d, ec);
  if (!fs::exists(fs::symlink_status(d, ec))) {
    fs::rename(t, d, ec);
    if (ec) {
      *why = dir_ + ": cannot move the finished outputs into place (" + ec.message() + ")";
      return false;
    }
    tmp_.clear();
    unlock();
    return true;
  }
  // A folder with other files (or earlier outputs, under --force): nbv's earlier outputs go,
  // the new files are moved in, every other file stays.
  if (removeNbvOutputs(dir_, outputs_, why) != 0) return false;
  std::vector<fs::path> files;
  for (auto it = fs::recursive_directory_iterator(t, ec); !ec && it != fs::end(it);
       it.increment(ec))
    if (!it->is_directory(ec)) files.push_back(it->path());
  for (const fs::path& f : files) {
    const fs::path to = d / f.lexically_relative(t);
    fs::create_directories(to.parent_path(), ec);
    fs::rename(f, to, ec);
    if (ec) {
      *why = to.string() + ": cannot move the finished output into place (" + ec.message() + ")";
      return false;
    }
  }
  fs::remove_all(t, ec);
  tmp_.clear();
  unlock();
  return true;
}

const std::vector<std::string> kSessionOutputs{
    "observations.csv",  "trajectory.csv", "summary.json",         "world_trajectory.csv",
    "frames/[0-9]*.png", "bundle.json",    "bundle_estimates.csv", "bundle_trajectory.csv"};
const std::vector<std::string> kRecordOutputs{"rig.yaml",        "poses.csv",     "targets.csv",
                                              "noise.yaml",      "odometry.yaml", "left/[0-9]*.png",
                                              "right/[0-9]*.png"};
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
    if (const int c = removeNbvOutputs(dir, nbv_outputs, why)) return c;
  }
  return ensureWritableDir(dir, why) ? 0 : 1;
}

}  // namespace nbv::app
