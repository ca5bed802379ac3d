// The one image reader: every image nbv reads (detect, calibrate, video, sequences) goes through
// it. The format is told from the file's first bytes, not its name, and the size its header
// declares is checked before anything is decoded, so a small file cannot make a decoder allocate
// gigabytes whatever it is called.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>

#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// What an image file's header declares.
struct ImageHeader {
  std::string format;  ///< "PNG", "JPEG", "BMP", "TIFF" or "PNM"
  int width = 0;
  int height = 0;
};

/// The header of the image file `path`: its format from the leading bytes (PNG, JPEG, BMP, TIFF,
/// PNM) and the size it declares. std::nullopt with *why = "<path>: <problem>" for a missing
/// file or folder, an unknown format, a corrupt header or a size outside 1..kMaxImageSide px per
/// side or above `max_pixels` px.
std::optional<ImageHeader> readImageHeader(const std::string& path, std::string* why,
                                           long long max_pixels = kMaxFramePixels);

/// Reads an image after readImageHeader passed: PNG strictly (readPng: the IEND chunk), other
/// formats by OpenCV. Flags as for cv::imread. std::nullopt with *why = "<path>: <problem>".
std::optional<cv::Mat> readImage(const std::string& path, std::string* why, int flags,
                                 long long max_pixels = kMaxFramePixels);

}  // namespace nbv
