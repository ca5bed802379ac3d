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

/// A rig written by nbv run --record: nbv's own rig file in a folder holding the noise.yaml and
/// targets.csv that the recording always writes beside it (SEQ/rig.yaml, or given with --rig), or
/// a bag's CameraInfo read without --rig beside RUN.noise.yaml and RUN.targets.csv.
bool runRecordingRig(const std::string& sequence, const std::string& rig_path,
                     const SequenceReader& reader) {
  const RigReadInfo& info = reader.rigInfo();
  if (reader.layout() == SequenceLayout::RosBag && rig_path.empty())
    return present(bagCompanion(sequence, ".noise.yaml")) &&
           present(bagCompanion(sequence, ".targets.csv"));
  if (info.format != "nbv rig file" || info.files.size() != 1) return false;
  const fs::path folder = fs::path(info.files.front()).parent_path();
  return present(folder / kSequenceNoiseFile) && present(folder / "targets.csv");
}

}  // namespace

bool resolveReplayShared(const ReplayShared& given, const std::string& sequence,
                         const std::string& rig_path, const SequenceReader& reader,
                         SessionOptions* so, std::string* why) {
  const std::string rig_name =
      reader.rigInfo().files.empty() ? std::string("the rig") : reader.rigInfo().files.front();
  std::string calibration_source;
  // A bag read with its CameraInfo: its recording's deviations are beside it.
  const bool bag_own = reader.layout() == SequenceLayout::RosBag && rig_path.empty();
  if (given.calibration) {
    so->shared.calibration = *given.calibration;
    calibration_source = "--calibration-sd " + given.calibration_text;
  } else if (reader.rig().calibration_sd) {
    so->shared.calibration = *reader.rig().calibration_sd;
    calibration_source = rig_name + " (calibration_sd)";
  } else if (bag_own && present(bagCompanion(sequence, kBagCalibrationSdSuffix))) {
    const std::string file = bagCompanion(sequence, kBagCalibrationSdSuffix);
    if (!parseCalibrationSdText(file, &so->shared.calibration, why, nullptr)) return false;
    calibration_source = file;
  } else if (runRecordingRig(sequence, rig_path, reader)) {
    so->shared.calibration = CalibrationUncertainty{};
  } else {
    so->shared.calibration = defaultCalibrationUncertainty();
    calibration_source = "the default (" + rig_name + " states no calibration_sd)";
  }
  std::string odometry_source;
  const fs::path own = reader.layout() == SequenceLayout::RosBag
                           ? fs::path(bagCompanion(sequence, ".odometry.yaml"))
                           : fs::path(sequence) / kSequenceOdometryFile;
  if (given.odometry) {
    so->shared.odometry = *given.odometry;
    odometry_source = "--odometry-sd " + given.odometry_text;
  } else if (present(own)) {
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
