#include "nbv/io/fisheye_rectify.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <sstream>

namespace nbv {
namespace {

constexpr double kPiF = 3.14159265358979323846;

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

bool fisheyeRectification(const cv::Mat& K1, const cv::Mat& D1, const cv::Mat& K2,
                          const cv::Mat& D2, const cv::Mat& R, const cv::Mat& T, cv::Size size,
                          double fov_deg, FisheyeRectification* out, std::string* why) {
  auto fail = [&](const std::string& what) {
    if (why) *why = "fisheye rectification: " + what;
    return false;
  };
  if (size.width <= 0 || size.height <= 0) return fail("the image size is not positive");
  if (!(fov_deg >= 0.0)) return fail("the field of view must be positive");
  cv::Mat k1, k2, d1, d2, r, t;
  K1.convertTo(k1, CV_64F);
  K2.convertTo(k2, CV_64F);
  D1.convertTo(d1, CV_64F);
  D2.convertTo(d2, CV_64F);
  R.convertTo(r, CV_64F);
  T.convertTo(t, CV_64F);
  if (r.total() == 3) cv::Rodrigues(r.reshape(1, 3), r);
  t = t.reshape(1, 3);
  FisheyeRectification f;
  try {
    cv::Mat P1, P2, Q;
    cv::fisheye::stereoRectify(k1, d1, k2, d2, size, r, t, f.R1, f.R2, P1, P2, Q,
                               cv::CALIB_ZERO_DISPARITY, size, 0.0, 1.0);
  } catch (const cv::Exception& e) {
    return fail(std::string("OpenCV rejected the model: ") + e.what());
  }
  f.R1.convertTo(f.R1, CV_64F);
  f.R2.convertTo(f.R2, CV_64F);
  f.raw_focal_px = 0.25 * (k1.at<double>(0, 0) + k1.at<double>(1, 1) + k2.at<double>(0, 0) +
                           k2.at<double>(1, 1));
  if (!(f.raw_focal_px > 0.0)) return fail("the raw focal lengths are not positive");
  const double half_w = 0.5 * size.width;
  if (fov_deg > 0.0) {
    if (fov_deg > kMaxFisheyeRectifiedFovDeg)
      return fail("a field of view of " + fmt(fov_deg) +
                  " deg is more than a pinhole image can hold (at most " +
                  fmt(kMaxFisheyeRectifiedFovDeg) + " deg)");
    f.focal_px = half_w / std::tan(0.5 * fov_deg * kPiF / 180.0);
  } else {
    f.focal_px = f.raw_focal_px;
  }
  f.fov_deg = 2.0 * std::atan(half_w / f.focal_px) * 180.0 / kPiF;
  if (f.fov_deg > kMaxFisheyeRectifiedFovDeg + 1e-9)
    return fail("the raw focal length " + fmt(f.raw_focal_px) + " px gives a field of view of " +
                fmt(f.fov_deg) + " deg on " + std::to_string(size.width) +
                " px, more than a pinhole image can hold (at most " +
                fmt(kMaxFisheyeRectifiedFovDeg) + " deg)");
  // The right camera in the rectified left frame: x'_1 = R2 x_1 = R2 R x_0 + R2 T = x'_0 + R2 T.
  const cv::Mat tr = f.R2 * t;
  const double tx = tr.at<double>(0), ty = tr.at<double>(1), tz = tr.at<double>(2);
  if (std::abs(ty) > 1e-6 * std::abs(tx) + 1e-12 || std::abs(tz) > 1e-6 * std::abs(tx) + 1e-12)
    return fail("the rectified baseline is not horizontal (R2 T = (" + fmt(tx) + ", " + fmt(ty) +
                ", " + fmt(tz) + ")): nbv needs a horizontal rig");
  const double cx = 0.5 * (size.width - 1), cy = 0.5 * (size.height - 1), fr = f.focal_px;
  f.P1 = (cv::Mat_<double>(3, 4) << fr, 0, cx, 0, 0, fr, cy, 0, 0, 0, 1, 0);
  f.P2 = f.P1.clone();
  f.P2.at<double>(0, 3) = fr * tx;
  *out = f;
  return true;
}

}  // namespace nbv
