// libFuzzer harness: observation logs (readObservationLog). A log read without error holds only
// finite numbers, and a row's estimate and covariance are both there or both absent (five empty
// fields: no estimate, never read as zeros).
#include "fuzz_util.hpp"
#include "nbv/io/observation_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const auto rows =
      nbv::readObservationLog(nbv::fuzz::inputFile(data, size, "observations.csv"), &why);
  if (!rows && why.find("observations.csv") == std::string::npos) std::abort();
  if (rows)
    for (const nbv::ObservationRow& r : *rows) {
      if (r.estimate.has_value() != r.covariance.has_value()) std::abort();
      if (r.estimate && !(r.estimate->allFinite() && r.covariance->allFinite())) std::abort();
      if (r.covariance && (*r.covariance)(0, 1) != (*r.covariance)(1, 0)) std::abort();
    }
  return 0;
}
