// The progress line of long commands on stderr.
#pragma once

#include <chrono>
#include <string>

namespace nbv::app {

/// The progress line of a long command on stderr: redrawn in place with \r on a terminal, a plain
/// line every few seconds otherwise (logs), nothing with --quiet.
class ProgressLine {
 public:
  explicit ProgressLine(bool quiet, double log_interval_s = 5.0);
  ~ProgressLine();
  /// The latest state (one line, no newline).
  void update(const std::string& line);
  /// A message that stays (a warning), printed on its own line even with --quiet.
  void note(const std::string& line);
  /// Ends the progress: the terminal line is closed; a log gets the last state if not yet printed.
  void finish();

 private:
  bool quiet_, tty_;
  double interval_s_;
  double last_print_s_ = -1e300;
  bool open_ = false;    ///< a terminal line is drawn and not yet closed
  std::string pending_;  ///< the last state, not yet printed
  std::chrono::steady_clock::time_point t0_;
  double now() const;
  void print(const std::string& line);
};

}  // namespace nbv::app
