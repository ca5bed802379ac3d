// PNG output of the viz images.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace nbv::viz {

/// Encodes img (8-bit, 1, 3 or 4 channels, or 16-bit) as PNG and writes it to path, whatever the
/// path's extension. False with *why naming the path when the image is empty, cannot be encoded,
/// or the file cannot be opened or written (missing folder, no permission, full disk).
bool writePng(const std::string& path, const cv::Mat& img, std::string* why = nullptr);

}  // namespace nbv::viz
