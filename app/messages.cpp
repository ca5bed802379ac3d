#include "messages.hpp"

#include <filesystem>
#include <iostream>

#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

int fail(const std::string& command, const std::string& message, int code) {
  std::cerr << "nbv " << command << ": error: " << message << "\n";
  return code;
}

std::string nameOptions(std::string why,
                        const std::vector<std::pair<std::string, std::string>>& phrase_options) {
  for (const auto& [phrase, option] : phrase_options) {
    const auto at = why.find(phrase);
    if (at != std::string::npos) why.insert(at + phrase.size(), " (" + option + ")");
  }
  return why;
}

std::string nameRigOptions(const std::string& why) {
  return nameOptions(why, {{kRigNeedsSquareSize, "convert the rig with nbv rig --square"},
                           {kRigNeedsUnit, "convert the rig with nbv rig --baseline-units"},
                           {kRigNeedsImageSize, "convert the rig with nbv rig --size WxH"},
                           {kRigNeedsBothFiles, "as --rig A,B"}});
}

bool warnNothingLocalized(const std::string& command, const std::string& source, int frames,
                          int frames_with_detections, int targets_localized,
                          const std::map<std::string, int>& rejections,
                          const DetectorOptions& detector) {
  if (targets_localized > 0) return false;
  if (frames_with_detections == 0) {
    std::cerr << "nbv " << command << ": warning: " << source << ": no tag detected in any of the "
              << frames << " frames (tried " << detector.family << " with a "
              << detector.border_bits << "-bit border"
              << (command == "replay"
                      ? ": wrong --family or --border-bits, images too dark, or not a tag sequence?"
                      : "")
              << ")\n";
    return true;
  }
  std::string reasons;
  std::string top;
  int top_count = 0;
  for (const auto& [reason, count] : rejections) {
    reasons += (reasons.empty() ? "" : ", ") + reason + " " + std::to_string(count);
    if (count > top_count) top = reason, top_count = count;
  }
  std::cerr << "nbv " << command << ": warning: " << source << ": tags were detected in "
            << frames_with_detections << " of " << frames
            << " frames but no tag was localized: every detection was rejected ("
            << (reasons.empty() ? "no stereo pair" : reasons) << ")";
  if (top == "non_positive_disparity")
    std::cerr << "; the disparities are negative: are the left and right images swapped?";
  else if (top == "one_image_only")
    std::cerr << "; no tag was seen by both cameras";
  else if (top == "rejected_by_subpixel_fusion")
    std::cerr << "; the subpixel fusion refused every observation (does the --noise file's "
                 "mean_px fit these cameras?)";
  std::cerr << "\n";
  return true;
}

}  // namespace nbv::app
