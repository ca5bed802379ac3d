#include "world_args.hpp"

#include "messages.hpp"
#include "nbv/io/world_file.hpp"

namespace nbv::app {

void addWorldOption(CLI::App* sub, std::string* spec) {
  std::string names;
  for (const std::string& n : World::presetNames()) names += (names.empty() ? "" : ", ") + n;
  sub->add_option("--world", *spec,
                  "The world's error sources (calibration, odometry, sensor; lib/doc/world.md): "
                  "a preset (" +
                      names + ") or a world file")
      ->capture_default_str();
}

int resolveWorldOption(const std::string& command, const std::string& spec, World* world) {
  std::string why;
  const auto w = resolveWorld(spec, &why);
  if (!w) return fail(command, "--world: " + why, 2);
  *world = *w;
  return 0;
}

}  // namespace nbv::app
