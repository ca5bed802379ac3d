// Whole-file outputs (summaries, PNG images, rig and scene files, finished CSV tables) are written
// to a temporary name next to the final one and renamed when complete, so a full disk, a killed
// process or a file-size limit never leaves a 0-byte or half file under the final name.
#pragma once

#include <string>

namespace nbv {

/// The temporary name writeFileAtomic uses for `path`: "<path>.part".
std::string partialName(const std::string& path);

/// True when `path` may be (re)written as a whole file: it is not empty, and it does not exist or
/// is a regular file (not a symbolic link, folder, FIFO, socket or device node: writing one would
/// replace it by a regular file, or write into a device). Otherwise *why = "<path>: <reason>".
bool checkReplaceable(const std::string& path, std::string* why);

/// Writes `bytes` to partialName(path), checks every byte reached the file system (write and
/// close succeeded), then renames it to `path`. On failure the temporary is removed, `path` is
/// left as it was, and *why = "<path>: write failed (<reason>)". Refuses (before writing) a path
/// that checkReplaceable refuses. Needs SIGXFSZ ignored (the app
/// does) for a file-size limit to show as a failed write rather than killing the process.
bool writeFileAtomic(const std::string& path, const std::string& bytes, std::string* why);

}  // namespace nbv
