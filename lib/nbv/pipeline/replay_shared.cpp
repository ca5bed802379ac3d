#include "nbv/pipeline/replay_shared.hpp"

#include <filesystem>

#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/rosbag_sequence.hpp"
#include "nbv/io/shared_errors_file.hpp"

namespace nbv {

namespace {
namespace fs = std::filesystem;

bool present(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

/// A recording of nbv run read with its own rig: the files nbv run --record always writes beside
/// the rig (a folder's noise.yaml and targets.csv, or a bag's RUN.noise.yaml and
/// RUN.targets.csv).
bool runRecording(const std::string& sequence, const std::string& rig_path,
                  const SequenceReader& reader) {
  if (!rig_path.empty()) return false;
  if (reader.layout() == SequenceLayout::RosBag)
    return present(bagCompanion(sequence, ".noise.yaml")) &&
           present(bagCompanion(sequence, ".targets.csv"));
  const fs::path seq(sequence);
  return reader.layout() == SequenceLayout::Design && present(seq / kSequenceNoiseFile) &&
         present(seq / "targets.csv");
}

}  // namespace

bool resolveReplayShared(const ReplayShared& given, const std::string& sequence,
                         const std::string& rig_path, const SequenceReader& reader,
                         SessionOptions* so, std::string* why) {
  const std::string rig_name =
      reader.rigInfo().files.empty() ? std::string("the rig") : reader.rigInfo().files.front();
  std::string calibration_source;
  if (given.calibration) {
    so->shared.calibration = *given.calibration;
    calibration_source = "--calibration-sd " + given.calibration_text;
  } else if (reader.rig().calibration_sd) {
    so->shared.calibration = *reader.rig().calibration_sd;
    calibration_source = rig_name + " (calibration_sd)";
  } else if (runRecording(sequence, rig_path, reader)) {
    so->shared.calibration = CalibrationUncertainty{};
  } else {
    so->shared.calibration = defaultCalibrationUncertainty();
    calibration_source = "the default (" + rig_name + " states no calibration_sd)";
  }
  std::string odometry_source;
  const fs::path own = fs::path(sequence) / kSequenceOdometryFile;
  if (given.odometry) {
    so->shared.odometry = *given.odometry;
    odometry_source = "--odometry-sd " + given.odometry_text;
  } else if (reader.layout() != SequenceLayout::RosBag && present(own)) {
    const auto o = loadOdometrySd(own.string(), why);
    if (!o) return false;
    so->shared.odometry = *o;
    odometry_source = own.string();
  } else {
    so->shared.odometry = OdometryUncertainty{};
  }
  so->shared_source.clear();
  if (!so->shared.active()) return true;
  so->shared_source =
      calibration_source.empty() ? "calibration: none" : "calibration: " + calibration_source;
  so->shared_source +=
      odometry_source.empty() ? "; odometry: none" : "; odometry: " + odometry_source;
  return true;
}

}  // namespace nbv
