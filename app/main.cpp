// nbv: active target localization with a stereo camera (Freundlich, Mordohai, Zavlanos).
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <system_error>

#include "commands.hpp"

namespace nbv::app {

std::string dataDir() {
  if (const char* env = std::getenv("NBV_DATA"); env && *env) return env;
  // Relative to the executable: <prefix>/bin/nbv -> <prefix>/share/nbv (in the build tree, a link
  // to the source tree's data/ at the same place).
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return (std::filesystem::path("..") / NBV_DATA_RELDIR).string();
  return (exe.parent_path() / NBV_DATA_RELDIR).lexically_normal().string();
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
