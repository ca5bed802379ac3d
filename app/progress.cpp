#include "progress.hpp"

#include <unistd.h>

#include <filesystem>
#include <iostream>

namespace nbv::app {
namespace fs = std::filesystem;

ProgressLine::ProgressLine(bool quiet, double log_interval_s)
    : quiet_(quiet),
      tty_(::isatty(STDERR_FILENO) == 1),
      interval_s_(log_interval_s),
      t0_(std::chrono::steady_clock::now()) {}

ProgressLine::~ProgressLine() {
  finish();
}

double ProgressLine::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

void ProgressLine::update(const std::string& line) {
  if (quiet_) return;
  const double t = now();
  // A terminal: redrawn at most ten times a second; a log: one line every interval_s_.
  if (t - last_print_s_ < (tty_ ? 0.1 : interval_s_)) {
    pending_ = line;
    return;
  }
  print(line);
  last_print_s_ = t;
}

void ProgressLine::print(const std::string& line) {
  if (tty_) {
    std::fprintf(stderr, "\r%s\033[K", line.c_str());
    open_ = true;
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
  pending_.clear();
}

void ProgressLine::note(const std::string& line) {
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
  std::fprintf(stderr, "%s\n", line.c_str());
}

void ProgressLine::finish() {
  if (!pending_.empty()) print(pending_);
  if (open_) std::fprintf(stderr, "\n");
  open_ = false;
}

}  // namespace nbv::app
