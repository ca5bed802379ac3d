// libFuzzer harness: an ASL sequence's mav0/cam0/data.csv (SequenceReader::open and next). The
// other files are fixed: a valid rig, mav0/cam1/data.csv naming one image, and that image.
#include <opencv2/imgcodecs.hpp>

#include "fuzz_util.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"

namespace {

const std::filesystem::path& aslDir() {
  static const std::filesystem::path dir = [] {
    const auto d = nbv::fuzz::scratchDir() / "asl";
    for (const char* cam : {"cam0", "cam1"})
      std::filesystem::create_directories(d / "mav0" / cam / "data");
    std::filesystem::create_directories(d / "mav0" / "cam0" / "data" / "sub");  // a folder
    nbv::RigFile rf;
    rf.rig.image_width = 24;
    rf.rig.image_height = 16;
    rf.rig.focal_px = 30;
    rf.rig.cx = 12;
    rf.rig.cy = 8;
    rf.rig.baseline_m = 0.05;
    nbv::saveRigFile((d / "rig.yaml").string(), rf, nullptr);
    const cv::Mat img(16, 24, CV_8UC1, cv::Scalar(128));
    for (const char* cam : {"cam0", "cam1"})
      cv::imwrite((d / "mav0" / cam / "data" / "1.png").string(), img);
    nbv::fuzz::writeFile(d / "mav0" / "cam1" / "data.csv", "#timestamp [ns],filename\n1,1.png\n");
    return d;
  }();
  return dir;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto& dir = aslDir();
  nbv::fuzz::writeFile(dir / "mav0" / "cam0" / "data.csv", data, size);
  std::string why;
  auto seq = nbv::SequenceReader::open(dir.string(), "", &why);
  if (!seq) {
    if (why.find(dir.string()) == std::string::npos) std::abort();  // names the file
    return 0;
  }
  nbv::SequenceFrame frame;
  while (seq->next(&frame, &why) != nbv::ReadStatus::End) {
  }
  return 0;
}
