#include "nbv_test/rectify_support.hpp"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "nbv/geometry/pose2.hpp"

namespace nbv::test {

StereoModel syntheticStereoModel(const StereoRig& nominal, double k1, double rotation_deg) {
  StereoModel m;
  m.image_size = cv::Size(nominal.image_width, nominal.image_height);
  const double f = nominal.focal_px;
  const double cx = nominal.cx - 0.5, cy = nominal.cy - 0.5;  // to OpenCV's pixel convention
  m.K1 = (cv::Mat_<double>(3, 3) << 1.01 * f, 0, cx + 3.2, 0, 1.01 * f, cy - 2.1, 0, 0, 1);
  m.K2 = (cv::Mat_<double>(3, 3) << 0.995 * f, 0, cx - 1.7, 0, 0.995 * f, cy + 2.4, 0, 0, 1);
  m.D1 = (cv::Mat_<double>(1, 5) << k1, 0.3 * k1 * k1, 4e-4, -3e-4, 0.0);
  m.D2 = (cv::Mat_<double>(1, 5) << 0.9 * k1, 0.2 * k1 * k1, -2e-4, 5e-4, 0.0);
  cv::Vec3d axis(0.3, 1.0, 0.2);
  axis *= (rotation_deg * kPi / 180.0) / cv::norm(axis);
  cv::Rodrigues(axis, m.R);
  const double b = nominal.baseline_m;
  m.T = (cv::Mat_<double>(3, 1) << -b, 0.01 * b, 0.02 * b);
  return m;
}

Unrectifier::Unrectifier(const Rectifier& rectifier) {
  // For every raw pixel (OpenCV coordinates: centre of pixel i at i), where it lands in the
  // rectified image.
  const cv::Size size = rectifier.imageSize();
  std::vector<cv::Point2f> grid;
  grid.reserve(static_cast<std::size_t>(size.area()));
  for (int v = 0; v < size.height; ++v)
    for (int u = 0; u < size.width; ++u)
      grid.emplace_back(static_cast<float>(u), static_cast<float>(v));
  for (Eye eye : kEyes) {
    const int i = eyeIndex(eye);
    std::vector<cv::Point2f> rect;
    rectifier.rawToRectifiedCv(eye, grid, &rect);
    map_x_[i].create(size, CV_32FC1);
    map_y_[i].create(size, CV_32FC1);
    std::size_t k = 0;
    for (int v = 0; v < size.height; ++v) {
      float* px = map_x_[i].ptr<float>(v);
      float* py = map_y_[i].ptr<float>(v);
      for (int u = 0; u < size.width; ++u, ++k) {
        px[u] = rect[k].x;
        py[u] = rect[k].y;
      }
    }
  }
}

void Unrectifier::apply(const cv::Mat& rect_left, const cv::Mat& rect_right, cv::Mat* raw_left,
                        cv::Mat* raw_right) const {
  cv::remap(rect_left, *raw_left, map_x_[0], map_y_[0], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(rect_right, *raw_right, map_x_[1], map_y_[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

bool unrectifyPair(const StereoModel& model, const cv::Mat& rect_left, const cv::Mat& rect_right,
                   cv::Mat* raw_left, cv::Mat* raw_right, std::string* why) {
  if (rect_left.size() != rect_right.size()) {
    if (why) *why = "unrectifyPair: left and right images differ in size";
    return false;
  }
  const auto rectifier = Rectifier::create(model, rect_left.size(), why);
  if (!rectifier) return false;
  Unrectifier(*rectifier).apply(rect_left, rect_right, raw_left, raw_right);
  return true;
}

}  // namespace nbv::test
