// SIGINT and SIGTERM turned into a flag that long commands poll, so that they stop with their
// outputs written.
#pragma once

#include <atomic>
#include <chrono>
#include <exception>
#include <future>
#include <memory>
#include <string>
#include <thread>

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

/// Ends the process now with kExitInterrupted after `message` on stderr (stdout flushed), without
/// unwinding: for an interrupt that arrives while a worker thread is inside a library call that
/// cannot be stopped (it is abandoned, never joined, and no destructor runs).
[[noreturn]] void exitInterrupted(const std::string& message);

/// Runs work() on a worker thread and returns its result (or rethrows its exception), the calling
/// thread watching `stop` meanwhile: a library call that polls no flag (OpenCV's calibrateCamera
/// runs for minutes on many views) still ends the command within a fraction of a second of
/// Ctrl-C or SIGTERM: work() is given 250 ms to return by itself (a call that polls the flag
/// returns with its own message), then exitInterrupted(on_interrupt). work() must not write outputs
/// (the caller writes them once it has the result, so an interrupt leaves the previous ones as they
/// were) and must only use what lives until the process ends (the caller's frame is never unwound).
template <typename F>
auto runInterruptibly(const std::atomic<bool>& stop, F work, const std::string& on_interrupt)
    -> decltype(work()) {
  using Result = decltype(work());
  auto done = std::make_shared<std::promise<Result>>();
  std::future<Result> result = done->get_future();
  std::thread worker([done, work = std::move(work)]() mutable {
    try {
      done->set_value(work());
    } catch (...) {
      done->set_exception(std::current_exception());
    }
  });
  while (result.wait_for(std::chrono::milliseconds(20)) != std::future_status::ready)
    // A library call that polls the flag itself (between images, between passes) returns with
    // its own message within this grace; one inside OpenCV does not.
    if (stop.load() && result.wait_for(std::chrono::milliseconds(250)) != std::future_status::ready)
      exitInterrupted(on_interrupt);
  worker.join();
  return result.get();
}

}  // namespace nbv::app
