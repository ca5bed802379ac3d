// The detector noise model's file (YAML): the model of stereo/detector_noise.hpp, written by
// `nbv detector-noise` and `nbv run --record`, read by run, replay, study and detect (--noise).
// Its keys are in CONVENTIONS.md ("Detector noise file").
#pragma once

#include <functional>
#include <optional>
#include <string>

#include "nbv/stereo/detector_noise.hpp"

namespace cv {
class FileStorage;
}

namespace nbv {

/// A recorded sequence's own detector noise model, SEQ/noise.yaml (written by `nbv run --record`;
/// replay uses it unless given --noise).
constexpr const char* kSequenceNoiseFile = "noise.yaml";

/// Writes the keys of the file's `report` map (how the model was measured); empty: no report.
using NoiseFileSection = std::function<void(cv::FileStorage&)>;

/// Writes the model (and, when given, the report under `report`). False with *why naming the file.
bool saveDetectorNoise(const std::string& path, const DetectorNoise& model,
                       const NoiseFileSection& report, std::string* why);
/// Reads a noise file; std::nullopt with *why naming the file and the key when a key is missing,
/// not a number, or the model is invalid (DetectorNoise::isValid).
std::optional<DetectorNoise> loadDetectorNoise(const std::string& path, std::string* why);

}  // namespace nbv
