#include "nbv/viz/png.hpp"

#include "nbv/io/atomic_file.hpp"
#include "nbv/viz/draw.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

namespace nbv::viz {

bool writePng(const std::string& path, const cv::Mat& img, std::string* why) {
  auto fail = [&](const std::string& msg) {
    if (why) *why = msg;
    return false;
  };
  if (img.empty()) return fail("cannot write an empty image to " + path);
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(".png", img, bytes))
      return fail("cannot encode the image as PNG for " + path);
  } catch (const cv::Exception& e) {
    return fail("cannot encode the image as PNG for " + path + ": " + e.what());
  }
  nameText(img, path);  // a layout test then finds the image's text boxes under its file name
  return writeFileAtomic(path, std::string(bytes.begin(), bytes.end()), why);
}

}  // namespace nbv::viz
