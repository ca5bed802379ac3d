// nbv scene: draw the paper's random target layouts, or check and print a scene file.
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/scene/scene_layout.hpp"

namespace nbv::app {
namespace {

struct SceneArgs {
  bool random = false;
  int targets = 4;
  std::uint64_t seed = 1;
  double tag_size = 0.2;
  std::string out;
  std::string scene;
};

void printScene(const Scene& s, std::ostream& os) {
  os << std::fixed << std::setprecision(4);
  os << "scene " << s.name << ": " << s.tags.size() << " " << s.family << " tags, camera start ("
     << s.start.r.x() << ", " << s.start.r.y() << ") heading " << s.start.theta << " rad\n";
  os << "rig " << s.rig.image_width << "x" << s.rig.image_height << " f " << s.rig.focal_px
     << " px, c (" << s.rig.cx << ", " << s.rig.cy << "), b " << s.rig.baseline_m << " m\n";
  for (const SceneTag& t : s.tags)
    os << "  tag " << t.id << " at (" << t.position.x() << ", " << t.position.y() << ") size "
       << t.size_m << " m yaw " << t.yaw << " rad\n";
}

int runScene(const SceneArgs& a) {
  std::string why;
  if (a.random) {
    if (a.out.empty()) {
      std::cerr << "nbv scene: --random needs --out FILE\n";
      return 2;
    }
    RandomSceneOptions o;
    o.n_targets = a.targets;
    o.seed = a.seed;
    o.tag_size_m = a.tag_size;
    auto s = randomScene(o, paperBaseScene(), &why);
    if (!s) {
      std::cerr << "nbv scene: " << why << "\n";
      return 1;
    }
    if (!saveScene(a.out, *s, &why)) {
      std::cerr << "nbv scene: " << why << "\n";
      return 1;
    }
    printScene(*s, std::cout);
    std::cout << "wrote " << a.out << "\n";
    return 0;
  }
  if (a.scene.empty()) {
    std::cerr << "nbv scene: give --random --targets N --seed S --out FILE, or --scene FILE\n";
    return 2;
  }
  auto s = loadScene(a.scene, &why);
  if (!s) {
    std::cerr << "nbv scene: " << why << "\n";
    return 1;
  }
  printScene(*s, std::cout);
  if (!checkLayout(*s, s->start, &why)) {
    std::cout << "warning: from the start pose, " << why << "\n";
  } else {
    std::cout << "every tag is visible and unoccluded from the start pose\n";
  }
  if (!a.out.empty() && !saveScene(a.out, *s, &why)) {
    std::cerr << "nbv scene: " << why << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

void addSceneCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<SceneArgs>();
  auto* sub = app.add_subcommand(
      "scene", "Draw a random target layout (paper Sec. V) or check and print a scene file");
  sub->add_flag("--random", args->random,
                "Draw tags uniformly in the unit circle, camera 1.5 m west facing east; redrawn "
                "until every tag is visible and unoccluded from the start");
  sub->add_option("--targets", args->targets, "Number of tags for --random")
      ->check(inIntRange(1, kMaxSceneTargets));
  sub->add_option("--seed", args->seed, "Random seed for --random")->check(inIntRange(0, kMaxSeed));
  sub->add_option("--tag-size", args->tag_size,
                  "Printed tag size incl. white border, metres, for --random")
      ->check(inRange(0.0, kMaxBoardLengthM, true));
  sub->add_option("--out", args->out, "Scene file to write (YAML)")->check(kNonEmptyPath);
  sub->add_option("--scene", args->scene, "Scene file to check and print (without --random)");
  sub->callback([args, exit_code] { *exit_code = runScene(*args); });
}

}  // namespace nbv::app
