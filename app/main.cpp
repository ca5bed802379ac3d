// nbv: active target localization with a stereo camera (Freundlich, Mordohai, Zavlanos).
#include <cstdlib>
#include <iostream>

#include "commands.hpp"

namespace nbv::app {

std::string dataDir() {
  if (const char* env = std::getenv("NBV_DATA")) return env;
  return NBV_DATA_DIR;
}

}  // namespace nbv::app

int main(int argc, char** argv) {
  CLI::App app{"nbv: next-best-view control of a stereo camera for target localization"};
  app.set_version_flag("--version", std::string("nbv ") + NBV_VERSION);
  app.require_subcommand(1);
  int exit_code = 0;
  nbv::app::addSimulateCommand(app, &exit_code);
  nbv::app::addSceneCommand(app, &exit_code);
  nbv::app::addRenderCommand(app, &exit_code);
  nbv::app::addRunCommand(app, &exit_code);
  nbv::app::addReplayCommand(app, &exit_code);
  nbv::app::addCalibrateCommand(app, &exit_code);
  nbv::app::addRenderBoardCommand(app, &exit_code);
  nbv::app::addDetectorNoiseCommand(app, &exit_code);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const std::exception& e) {
    std::cerr << "nbv: error: " << e.what() << "\n";
    return 1;
  }
  return exit_code;
}
