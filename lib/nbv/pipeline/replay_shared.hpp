// The shared errors `nbv replay` considers (lib/doc/fusions.md, "Where the uncertainty comes
// from"; lib/CONVENTIONS.md, "Shared errors of a replay"). The calibration's, first found of:
//  1. ReplayShared::calibration (replay's --calibration-sd);
//  2. the rig file's calibration_sd (SEQ/rig.yaml, --rig, or a recording of a non-ideal run;
//     for a bag read with its CameraInfo, RUN.calibration_sd.yaml beside it);
//  3. nothing, for the rig of a recording of nbv run (nbv's rig file in a folder beside the
//     noise.yaml and targets.csv that nbv run --record always writes with it, as SEQ/rig.yaml or
//     given with --rig; or a bag's CameraInfo beside RUN.noise.yaml and RUN.targets.csv): a
//     rendered recording declares itself exact unless its rig.yaml says otherwise, as the run of
//     the ideal world considered nothing;
//  4. the stated default, defaultCalibrationUncertainty(), for every other rig (nbv's own without
//     the key, EuRoC, Kalibr, ROS, ORB-SLAM, OpenCV).
// The odometry drift's: ReplayShared::odometry (--odometry-sd), else SEQ/odometry.yaml (a bag's
// RUN.odometry.yaml; a recording of a run whose world drifts), else none (the recorded poses
// taken as exact).
#pragma once

#include <optional>
#include <string>

#include "nbv/io/sequence.hpp"
#include "nbv/pipeline/session.hpp"

namespace nbv {

/// What the user gave instead of the sequence's own statement (unset: the rules above).
struct ReplayShared {
  std::optional<CalibrationUncertainty> calibration;
  std::string calibration_text;  ///< as given, for summary.json's source
  std::optional<OdometryUncertainty> odometry;
  std::string odometry_text;
};

/// Fills so->shared (calibration and odometry) and so->shared_source by the rules above, for
/// the sequence `sequence` (a folder or a bag) read by `reader` with the rig `rig_path` ("" for
/// the sequence's own). False with *why naming the file when SEQ/odometry.yaml cannot be read.
bool resolveReplayShared(const ReplayShared& given, const std::string& sequence,
                         const std::string& rig_path, const SequenceReader& reader,
                         SessionOptions* so, std::string* why);

}  // namespace nbv
