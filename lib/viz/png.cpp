#include "viz/png.hpp"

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
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    const int err = errno;
    return fail("cannot open " + path + " for writing" +
                (err ? std::string(": ") + std::strerror(err) : std::string()));
  }
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return fail("error while writing " + path);
  return true;
}

}  // namespace nbv::viz
