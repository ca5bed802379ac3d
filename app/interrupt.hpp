// SIGINT and SIGTERM turned into a flag that long commands poll, so that they stop with their
// outputs written.
#pragma once

#include <atomic>

namespace nbv::app {

/// While alive, Ctrl-C (SIGINT) and SIGTERM (what batch schedulers and `kill` send) set flag()
/// instead of killing the process, so a long command can stop cleanly with its outputs written
/// (summary.json with "stopped_early": true) and exit with kExitInterrupted.
class InterruptGuard {
 public:
  InterruptGuard();
  ~InterruptGuard();
  const std::atomic<bool>& flag() const;
};

}  // namespace nbv::app
