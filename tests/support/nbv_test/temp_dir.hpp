// A scratch folder per test.
#pragma once

#include <filesystem>
#include <string>

namespace nbv::test {

/// A fresh, empty folder under the system temp dir, named after the process, the running test
/// and `tag` (so that concurrent runs, e.g. a Release and a sanitizer build, stay apart), removed
/// with everything in it when it goes out of scope.
class TempDir {
 public:
  explicit TempDir(const std::string& tag = "");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::string str() const { return path_.string(); }
  std::string operator/(const std::string& rel) const { return (path_ / rel).string(); }

 private:
  std::filesystem::path path_;
};

/// A file's bytes ("" when it cannot be read).
std::string readText(const std::string& path);
/// Writes `text` to `path` (creating its folder), replacing the file.
void writeText(const std::string& path, const std::string& text);

}  // namespace nbv::test
