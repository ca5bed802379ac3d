// Input files that can be read only once: pipes, FIFOs, terminals (nbv rig /dev/stdin < r.yaml,
// nbv rig <(ssh robot cat rig.yaml)).
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "nbv/io/rig_file.hpp"

namespace nbv::app {

/// A file named on the command line, readable by readers that open it more than once (the rig
/// readers recognise a format by its content, then read it). A regular file or a folder is used
/// as it is; a pipe, FIFO or other stream is copied once, at most max_bytes, into a private
/// temporary file of the same name, removed with this object. Messages about the temporary are
/// given back with the name the user gave (named()).
class StreamInput {
 public:
  StreamInput() = default;
  StreamInput(const StreamInput&) = delete;
  StreamInput& operator=(const StreamInput&) = delete;
  ~StreamInput();
  /// False with *why naming `path` when it cannot be read or holds more than max_bytes (`kind`
  /// names the file: "rig file").
  bool open(const std::string& path, std::size_t max_bytes, const std::string& kind,
            std::string* why);
  /// The path to read (the temporary for a stream).
  const std::string& path() const { return path_; }
  /// `text` with the temporary's path replaced by the name given to open().
  std::string named(std::string text) const;

 private:
  std::string given_, path_, temp_dir_;
};

/// loadRigFile of a path that may also be a pipe or FIFO (--rig /dev/stdin, --rig <(...)).
std::optional<RigFile> loadRigFileOrStream(const std::string& path, std::string* why);

}  // namespace nbv::app
