#include "stream_input.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "nbv/io/yaml_reader.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

StreamInput::~StreamInput() {
  if (temp_dir_.empty()) return;
  std::error_code ec;
  fs::remove_all(temp_dir_, ec);
}

bool StreamInput::open(const std::string& path, std::size_t max_bytes, const std::string& kind,
                       std::string* why) {
  given_ = path_ = path;
  struct stat st {};
  // A missing file, a regular file or a folder: the readers say what they make of it.
  if (::stat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode) || S_ISDIR(st.st_mode)) return true;
  auto fail = [&](const std::string& what) {
    if (why) *why = path + ": " + what;
    return false;
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail(std::string("cannot open (") + std::strerror(errno) + ")");
  std::string text;
  std::vector<char> buf(1 << 16);
  bool too_large = false;
  for (;;) {
    const ssize_t n = ::read(fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int e = errno;
      ::close(fd);
      return fail(std::string("cannot read (") + std::strerror(e) + ")");
    }
    if (n == 0) break;
    text.append(buf.data(), static_cast<std::size_t>(n));
    if (text.size() > max_bytes) {
      too_large = true;
      break;
    }
  }
  ::close(fd);
  if (too_large)
    return fail("too large for a " + kind + " (more than " + std::to_string(max_bytes >> 20) +
                " MiB read from this pipe)");
  std::string dir = (fs::temp_directory_path() / "nbv-input-XXXXXX").string();
  if (!::mkdtemp(dir.data()))
    return fail(std::string("cannot make a temporary copy of this stream (") +
                std::strerror(errno) + ")");
  temp_dir_ = dir;
  std::string name = fs::path(path).filename().string();
  if (name.empty() || name == "." || name == "..") name = "input";
  path_ = (fs::path(dir) / name).string();
  std::ofstream out(path_, std::ios::binary);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) return fail("cannot make a temporary copy of this stream");
  return true;
}

std::string StreamInput::named(std::string text) const {
  if (path_ == given_) return text;
  for (std::size_t at = text.find(path_); at != std::string::npos;
       at = text.find(path_, at + given_.size()))
    text.replace(at, path_.size(), given_);
  return text;
}

std::optional<RigFile> loadRigFileOrStream(const std::string& path, std::string* why) {
  StreamInput input;
  if (!input.open(path, kMaxYamlBytes, "rig file", why)) return std::nullopt;
  auto rf = loadRigFile(input.path(), why);
  if (!rf && why) *why = input.named(*why);
  return rf;
}

}  // namespace nbv::app
