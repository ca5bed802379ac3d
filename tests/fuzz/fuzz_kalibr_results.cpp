// libFuzzer harness: Kalibr's results-cam.txt (io/kalibr_results.hpp). A refusal names the file;
// an accepted file gives finite, non-negative deviations and a valid calibration_sd.
#include <cmath>

#include "fuzz_util.hpp"
#include "nbv/io/kalibr_results.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string why;
  const auto d = nbv::parseKalibrResults(text, "results-cam.txt", {}, &why);
  if (!d) {
    if (why.rfind("results-cam.txt: ", 0) != 0) std::abort();
    return 0;
  }
  for (const auto& e : d->eyes)
    for (double v : {e.sd_fx, e.sd_fy, e.sd_cx, e.sd_cy, e.sd_k1})
      if (!(v >= 0.0 && std::isfinite(v))) std::abort();
  if (!(d->baseline_m > 0.0) || !(d->sd_baseline_m >= 0.0)) std::abort();
  const nbv::CalibrationUncertainty u = nbv::calibrationUncertaintyOf(*d, nbv::StereoRig{});
  if (!u.isValid("", nullptr)) std::abort();
  return 0;
}
