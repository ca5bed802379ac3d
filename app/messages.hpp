// What the commands tell the user on stderr: errors with the option that caused them, and the end
// of a run that localized nothing.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "nbv/detect/apriltag_detector.hpp"

namespace nbv::app {

/// Prints "nbv <command>: error: <message>" to stderr and returns code.
int fail(const std::string& command, const std::string& message, int code = 1);
/// The library's messages speak of values ("give the board's square size in metres"); this adds
/// " (option)" after each of the given library phrases found in `why`, naming the app's option
/// that gives that value.
std::string nameOptions(std::string why,
                        const std::vector<std::pair<std::string, std::string>>& phrase_options);
/// nameOptions for readRig's remedies, as given to a command reading a sequence's rig (--rig;
/// the file conversions are nbv rig's options).
std::string nameRigOptions(const std::string& why);
/// The end of a run or replay that localized nothing: a warning on stderr naming the cause (no
/// tag detected, or every detection rejected, with the reasons counted and, for negative
/// disparities, the hint that left and right are swapped; the family and border tried when no
/// tag was detected). True when it warned (the command then
/// exits with kExitNoDetection), false when some tag was localized.
bool warnNothingLocalized(const std::string& command, const std::string& source, int frames,
                          int frames_with_detections, int targets_localized,
                          const std::map<std::string, int>& rejections,
                          const DetectorOptions& detector);

}  // namespace nbv::app
