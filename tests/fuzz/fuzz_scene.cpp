// libFuzzer harness: scene files (loadScene).
#include "fuzz_util.hpp"
#include "nbv/io/scene_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const auto scene = nbv::loadScene(nbv::fuzz::inputFile(data, size, "scene.yaml"), &why);
  if (!scene && why.find("scene.yaml") == std::string::npos) std::abort();
  if (scene && !scene->rig.isValid()) std::abort();
  return 0;
}
