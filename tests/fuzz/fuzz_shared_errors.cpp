// libFuzzer harness: the shared errors' files and option texts (io/shared_errors_file.hpp): an
// odometry.yaml, a file with a calibration_sd map, and replay's --calibration-sd /
// --odometry-sd KEY=VALUE texts.
#include "fuzz_util.hpp"
#include "nbv/io/shared_errors_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const std::string path = nbv::fuzz::inputFile(data, size, "odometry.yaml");
  const auto o = nbv::loadOdometrySd(path, &why);
  if (!o && why.find("odometry.yaml") == std::string::npos) std::abort();  // names the file
  if (o && !(o->scale_drift >= 0 && o->heading_drift_deg_per_m >= 0)) std::abort();
  nbv::CalibrationUncertainty c;
  bool file_error = false;
  why.clear();
  const bool ok = nbv::parseCalibrationSdText(path, &c, &why, &file_error);
  if (!ok && (!file_error || why.find("odometry.yaml") == std::string::npos)) std::abort();
  if (ok && !c.isValid("", nullptr)) std::abort();
  // The same bytes as an option's text (a KEY=VALUE list; a text without '=' would name a file).
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (text.find('=') != std::string::npos) {
    if (nbv::parseCalibrationSdText(text, &c, &why, &file_error) &&
        (file_error || !c.isValid("", nullptr)))
      std::abort();
    nbv::OdometryUncertainty od;
    if (nbv::parseOdometrySdText(text, &od, &why, &file_error) &&
        (file_error || !(od.scale_drift >= 0 && od.heading_drift_deg_per_m >= 0)))
      std::abort();
  }
  return 0;
}
