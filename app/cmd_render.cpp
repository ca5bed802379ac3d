// nbv render: render the rectified stereo pair of a scene from a camera pose.
#include <filesystem>
#include <iostream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "commands.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv/viz/png.hpp"
#include "option_checks.hpp"

namespace nbv::app {
namespace {

struct RenderArgs {
  std::string scene;
  std::string pose;  // "x,y,theta"; empty = the scene's start pose
  std::string out;
  bool force = false;
  TagArgs tags;
};

int runRender(const RenderArgs& a) {
  std::string why;
  auto scene = loadScene(a.scene, &why);
  if (!scene) {
    std::cerr << "nbv render: " << why << "\n";
    return 1;
  }
  if (!a.tags.resolve(&scene->family, &scene->border_bits, &why)) return fail("render", why, 2);
  Pose2 pose = scene->start;
  if (!a.pose.empty() && !parsePoseOption("--pose", a.pose, &pose, &why)) {
    std::cerr << "nbv render: " << why << "\n";
    return 2;
  }
  OutputFolder folder;  // written into a temporary sibling, moved into place at the end
  if (const int c = folder.open("--out", a.out, a.force, kRenderOutputs, &why))
    return fail("render", why, c);
  auto renderer = StereoRenderer::create(*scene, defaultParallelEyes(), &why);
  if (!renderer) {
    std::cerr << "nbv render: " << a.scene << ": " << why << "\n";
    return 1;
  }
  cv::Mat left, right;
  if (!renderer->render(pose, &left, &right, &why)) {
    std::cerr << "nbv render: " << why << "\n";
    return 1;
  }
  const std::string lp = (std::filesystem::path(a.out) / "left.png").string();
  const std::string rp = (std::filesystem::path(a.out) / "right.png").string();
  const std::filesystem::path tmp(folder.path());
  if (!viz::writePng((tmp / "left.png").string(), left, &why) ||
      !viz::writePng((tmp / "right.png").string(), right, &why) || !folder.commit(&why)) {
    std::cerr << "nbv render: error: " << folder.named(why) << "\n";
    return 1;
  }
  std::cout << "wrote " << lp << " and " << rp << " (" << left.cols << "x" << left.rows
            << ") from pose " << pose.r.x() << "," << pose.r.y() << "," << pose.theta << "\n";
  return 0;
}

}  // namespace

void addRenderCommand(CLI::App& app, int* exit_code) {
  auto args = std::make_shared<RenderArgs>();
  auto* sub = app.add_subcommand("render", "Render a scene's rectified stereo pair (OSMesa)");
  sub->add_option("--scene", args->scene, "Scene file (YAML)")->required();
  sub->add_option("--pose", args->pose,
                  "Rig pose x,y,theta (m, m, rad; heading CCW from east); default: the scene's "
                  "start pose");
  sub->add_option("--out", args->out, "Output folder for left.png and right.png")
      ->required()
      ->check(kNonEmptyPath);
  sub->add_flag("--force", args->force,
                "Write into an existing non-empty --out, replacing left.png and right.png");
  args->tags.add(sub, " (default: the scene's family and border_bits)");
  sub->callback([args, exit_code] { *exit_code = runRender(*args); });
}

}  // namespace nbv::app
