#include "nbv/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace nbv {

std::string partialName(const std::string& path) {
  return path + ".part";
}

bool checkReplaceable(const std::string& path, std::string* why) {
  if (path.empty()) {
    if (why) *why = "an empty file name";
    return false;
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0 || S_ISREG(st.st_mode)) return true;
  const char* kind = S_ISLNK(st.st_mode)                          ? "a symbolic link"
                     : S_ISDIR(st.st_mode)                        ? "a folder"
                     : S_ISFIFO(st.st_mode)                       ? "a FIFO (named pipe)"
                     : S_ISSOCK(st.st_mode)                       ? "a socket"
                     : S_ISCHR(st.st_mode) || S_ISBLK(st.st_mode) ? "a device node"
                                                                  : "not a regular file";
  if (why)
    *why = path + ": exists and is " + kind + "; nbv replaces only regular files (remove it or " +
           "choose another name)";
  return false;
}

bool writeFileAtomic(const std::string& path, const std::string& bytes, std::string* why) {
  if (!checkReplaceable(path, why)) return false;
  const std::string part = partialName(path);
  auto fail = [&](const char* what, int err) {
    if (why)
      *why = path + ": write failed (" + what +
             (err ? std::string(": ") + std::strerror(err) : "") + ")";
    ::unlink(part.c_str());
    return false;
  };
  const int fd = ::open(part.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC | O_NOFOLLOW, 0666);
  if (fd < 0) {
    const int err = errno;
    if (why) *why = path + ": cannot open for writing (" + std::strerror(err) + ")";
    return false;
  }
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      return fail(err == ENOSPC ? "disk full" : err == EFBIG ? "file size limit" : "write", err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) return fail("close", errno);
  if (std::rename(part.c_str(), path.c_str()) != 0) return fail("rename", errno);
  return true;
}

}  // namespace nbv
