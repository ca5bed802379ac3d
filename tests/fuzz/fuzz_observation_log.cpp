// libFuzzer harness: observation logs (readObservationLog).
#include "fuzz_util.hpp"
#include "nbv/io/observation_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const auto rows =
      nbv::readObservationLog(nbv::fuzz::inputFile(data, size, "observations.csv"), &why);
  if (!rows && why.find("observations.csv") == std::string::npos) std::abort();
  return 0;
}
