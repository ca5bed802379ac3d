// libFuzzer harness: poses.csv and targets.csv (readPosesCsv, readTargetsCsv).
#include "fuzz_util.hpp"
#include "nbv/io/sequence.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = nbv::fuzz::inputFile(data, size, "poses.csv");
  std::string why;
  if (!nbv::readPosesCsv(path, &why) && why.find("poses.csv") == std::string::npos) std::abort();
  why.clear();
  if (!nbv::readTargetsCsv(path, &why) && why.find("poses.csv") == std::string::npos) std::abort();
  return 0;
}
