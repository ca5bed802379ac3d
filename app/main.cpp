// nbv: active target localization with a stereo camera (Freundlich, Mordohai, Zavlanos).
// Exit codes: 0 success, 1 runtime error (a file that cannot be read or written, ...), 2 usage
// error (one line naming the option, value or command, then the usage), 130 stopped by Ctrl-C.
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "nbv/detect/apriltag_detector.hpp"

int main(int argc, char** argv) {
  using namespace nbv::app;
  nbv::keepDetectorBuffersInTheHeap();
  CLI::App app;
  int exit_code = 0;
  addCommands(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    return reportUsageError(e, app, std::vector<std::string>(argv + 1, argv + argc), std::cerr);
  } catch (const std::exception& e) {
    std::cerr << "nbv: error: " << e.what() << "\n";
    return 1;
  }
  if (exit_code == 2) printCommandUsage(app);  // a command's own usage error
  return exit_code;
}
