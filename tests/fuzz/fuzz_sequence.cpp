// libFuzzer harness: a nbv-layout sequence whose poses.csv, targets.csv and left/000000.png
// come from the input (split at "\n--\n" markers), with a fixed rig and right image; runs
// SequenceReader::open and next over every frame.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_util.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"

namespace {

const std::filesystem::path& seqDir() {
  static const std::filesystem::path dir = [] {
    const auto d = nbv::fuzz::scratchDir() / "seq";
    std::filesystem::create_directories(d / "left");
    std::filesystem::create_directories(d / "right");
    nbv::RigFile rf;
    rf.rig.image_width = 24;
    rf.rig.image_height = 16;
    rf.rig.focal_px = 30;
    rf.rig.cx = 12;
    rf.rig.cy = 8;
    rf.rig.baseline_m = 0.05;
    nbv::saveRigFile((d / "rig.yaml").string(), rf, nullptr);
    const cv::Mat img(16, 24, CV_8UC1, cv::Scalar(128));
    cv::imwrite((d / "right" / "000000.png").string(), img);
    cv::imwrite((d / "right" / "000001.png").string(), img);
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& dir = seqDir();
  std::string poses, rest, targets, png;
  nbv::fuzz::splitInput(data, size, "\n--\n", &poses, &rest);
  nbv::fuzz::splitInput(reinterpret_cast<const std::uint8_t*>(rest.data()), rest.size(), "\n--\n",
                        &targets, &png);
  nbv::fuzz::writeFile(dir / "poses.csv", poses);
  nbv::fuzz::writeFile(dir / "targets.csv", targets);
  nbv::fuzz::writeFile(dir / "left" / "000000.png", png);
  std::string why;
  auto seq = nbv::SequenceReader::open(dir.string(), "", &why);
  if (!seq) {
    if (why.find(dir.string()) == std::string::npos) std::abort();
    return 0;
  }
  nbv::SequenceFrame frame;
  while (seq->next(&frame, &why) != nbv::ReadStatus::End) {
    if (!frame.left.empty() && frame.left.type() != CV_8UC1) std::abort();
  }
  return 0;
}
