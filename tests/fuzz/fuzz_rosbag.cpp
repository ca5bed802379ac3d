// libFuzzer harness: the input as a ROS 1 bag (run.bag), read as a sequence by
// SequenceReader::open (topics by the usual names, the rig from its CameraInfo; then again with a
// fixed rig file) and next over every frame. Without bag support the bag is refused.
#include "fuzz_util.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"

namespace {

const std::string& rigPath() {
  static const std::string path = [] {
    const auto p = nbv::fuzz::scratchDir() / "rig.yaml";
    nbv::RigFile rf;
    rf.rig.image_width = 24;
    rf.rig.image_height = 16;
    rf.rig.focal_px = 30;
    rf.rig.cx = 12;
    rf.rig.cy = 8;
    rf.rig.baseline_m = 0.05;
    nbv::saveRigFile(p.string(), rf, nullptr);
    return p.string();
  }();
  return path;
}

void readAll(const std::string& bag, const std::string& rig) {
  std::string why;
  auto seq = nbv::SequenceReader::open(bag, rig, &why);
  if (!seq) {
    if (why.find(bag) == std::string::npos) std::abort();  // a refusal names the bag
    return;
  }
  nbv::SequenceFrame frame;
  while (seq->next(&frame, &why) != nbv::ReadStatus::End) {
    if (!frame.left.empty() && frame.left.type() != CV_8UC1) std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bag = nbv::fuzz::inputFile(data, size, "run.bag");
  readAll(bag, "");
  readAll(bag, rigPath());
  return 0;
}
