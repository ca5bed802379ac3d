// Running the built `nbv` executable from end-to-end tests.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <string>
#include <vector>

#include "nbv_test/temp_dir.hpp"

namespace nbv::test {

/// What a run of the binary left behind.
struct CommandResult {
  int exit_code = -1;  ///< the exit status, or 128 + signal
  std::string out, err;
  long max_rss_kb = 0;  ///< the child's peak resident memory (getrusage via wait4)
  std::string command;  ///< for messages
};

/// Runs the nbv binary with `args` (no shell; stdin from /dev/null), stdout and stderr captured
/// to files in `dir`. `no_asan_quarantine`: sets ASAN_OPTIONS=quarantine_size_mb=0 for the
/// child, so that under AddressSanitizer freed memory is reused and the peak RSS measures live
/// memory.
CommandResult runNbv(const std::vector<std::string>& args, const std::filesystem::path& dir,
                     bool no_asan_quarantine = false);
/// The same with the arguments as one line, split into words like a shell would (blanks
/// separate, '...' and "..." group; no expansion): runNbv("rig 'a b.yaml' --out x", dir).
CommandResult runNbv(const std::string& command_line, const TempDir& dir);

/// Starts the nbv binary with `args` in the background (stdout and stderr to bg_stdout.txt and
/// bg_stderr.txt in `dir`); returns its pid.
pid_t spawnNbv(const std::vector<std::string>& args, const TempDir& dir);

/// A command line split into words as runNbv(command_line) does.
std::vector<std::string> splitWords(const std::string& command_line);

}  // namespace nbv::test
