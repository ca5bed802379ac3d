#include "interrupt.hpp"

#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "commands.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

namespace {
std::atomic<bool> g_interrupted{false};
extern "C" void nbvOnInterrupt(int) {
  g_interrupted.store(true);
}
// A file-size limit (ulimit -f) must show as a failed write (EFBIG), handled like a full disk,
// not kill the process with SIGXFSZ before it can report which file it could not write.
const bool g_sigxfsz_ignored = [] {
  std::signal(SIGXFSZ, SIG_IGN);
  return true;
}();
}  // namespace

InterruptGuard::InterruptGuard() {
  (void)g_sigxfsz_ignored;
  g_interrupted.store(false);
  std::signal(SIGINT, nbvOnInterrupt);
  std::signal(SIGTERM, nbvOnInterrupt);
}
InterruptGuard::~InterruptGuard() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}
const std::atomic<bool>& InterruptGuard::flag() const {
  return g_interrupted;
}

void exitInterrupted(const std::string& message) {
  std::cout.flush();
  std::cerr << message << "\n";
  std::cerr.flush();
  std::_Exit(kExitInterrupted);
}

}  // namespace nbv::app
