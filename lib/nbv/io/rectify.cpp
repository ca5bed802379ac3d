#include "nbv/io/rectify.hpp"

#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace nbv {
namespace {

// Iterations of the distortion inversion in undistortPoints: OpenCV's default (5) leaves errors
// of a tenth of a pixel at the corners of strongly distorted images. These stop once the point
// reprojects within 1e-7 px of the input (or after 100 iterations).
const cv::TermCriteria kUndistortCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100,
                                          1e-7);

bool toDouble(const cv::Mat& in, int rows, int cols, const char* name, cv::Mat* out,
              std::string* why) {
  if (in.empty() || in.channels() != 1 || in.rows != rows || in.cols != cols) {
    if (why)
      *why = std::string("stereo model: ") + name + " must be " + std::to_string(rows) + "x" +
             std::to_string(cols) + " (got " + std::to_string(in.rows) + "x" +
             std::to_string(in.cols) + "x" + std::to_string(in.channels()) + ")";
    return false;
  }
  in.convertTo(*out, CV_64F);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      if (!std::isfinite(out->at<double>(r, c))) {
        if (why) *why = std::string("stereo model: ") + name + " holds a non-finite value";
        return false;
      }
  return true;
}

bool distortion(const cv::Mat& in, DistortionModel model, const char* name, cv::Mat* out,
                std::string* why) {
  const int n = static_cast<int>(in.total()) * in.channels();
  const bool fisheye = model == DistortionModel::Equidistant;
  const bool count_ok = fisheye ? n == 4 : (n == 4 || n == 5 || n == 8 || n == 12 || n == 14);
  if (in.empty() || in.channels() != 1 || (in.rows != 1 && in.cols != 1) || !count_ok) {
    if (why)
      *why = std::string("stereo model: ") + name +
             (fisheye ? " must be a vector of 4 equidistant (k1..k4) coefficients"
                      : " must be a vector of 4, 5, 8, 12 or 14 distortion coefficients");
    return false;
  }
  return toDouble(in.reshape(1, 1), 1, n, name, out, why);
}

// R (3x3, or a Rodrigues vector) and T of the model as 3x3 and 3x1 doubles.
bool relativePose(const StereoModel& model, cv::Mat* R, cv::Mat* T, std::string* why) {
  if (model.R.total() == 3) {  // a Rodrigues vector
    cv::Mat rvec;
    if (!toDouble(model.R.reshape(1, 3), 3, 1, "R", &rvec, why)) return false;
    cv::Rodrigues(rvec, *R);
  } else if (!toDouble(model.R, 3, 3, "R", R, why)) {
    return false;
  }
  if (model.T.total() * model.T.channels() != 3) {
    if (why) *why = "stereo model: T must have 3 elements";
    return false;
  }
  return toDouble(model.T.reshape(1, 3), 3, 1, "T", T, why);
}

// The rectified projections must describe nbv's rig: one focal length (square pixels), the
// cameras side by side with one cx, the right camera to the right of the left.
bool checkRectifiedProjections(const cv::Mat& P1, const cv::Mat& P2, std::string* why) {
  auto fail = [&](const std::string& what) {
    if (why) *why = "stereo model: " + what;
    return false;
  };
  const double f = P1.at<double>(0, 0);
  if (!(f > 0.0)) return fail("rectified focal length P1(0,0) is not positive");
  if (std::abs(P1.at<double>(1, 1) - f) > 1e-6 * f || std::abs(P2.at<double>(0, 0) - f) > 1e-6 * f)
    return fail("P1 and P2 must share one focal length (square pixels)");
  if (std::abs(P2.at<double>(1, 3)) > 1e-9 * std::max(1.0, std::abs(P2.at<double>(0, 3))))
    return fail("P2(1,3) != 0: the rig is vertical, nbv needs a horizontal rig");
  if (std::abs(P1.at<double>(0, 2) - P2.at<double>(0, 2)) > 1e-6)
    return fail("P1 and P2 have different cx (not CALIB_ZERO_DISPARITY)");
  if (!(-P2.at<double>(0, 3) / f > 0.0))
    return fail(
        "P2(0,3) >= 0: the right camera is not to the right of the left one (T_x must be "
        "negative)");
  return true;
}

}  // namespace

bool Rectifier::computeRectification(const StereoModel& model, const cv::Mat& R, const cv::Mat& T,
                                     std::string* why) {
  const bool given =
      !model.R1.empty() && !model.R2.empty() && !model.P1.empty() && !model.P2.empty();
  if (given)
    return toDouble(model.R1, 3, 3, "R1", &R_[0], why) &&
           toDouble(model.R2, 3, 3, "R2", &R_[1], why) &&
           toDouble(model.P1, 3, 4, "P1", &P_[0], why) &&
           toDouble(model.P2, 3, 4, "P2", &P_[1], why);
  cv::Mat Q;
  if (fisheye_)
    cv::fisheye::stereoRectify(K_[0], D_[0], K_[1], D_[1], size_, R, T, R_[0], R_[1], P_[0], P_[1],
                               Q, cv::CALIB_ZERO_DISPARITY, size_, 0.0, 1.0);
  else
    cv::stereoRectify(K_[0], D_[0], K_[1], D_[1], size_, R, T, R_[0], R_[1], P_[0], P_[1], Q,
                      cv::CALIB_ZERO_DISPARITY, 0.0, size_);
  return true;
}

void Rectifier::computeMaps() {
  for (int i = 0; i < 2; ++i) {
    if (fisheye_)
      cv::fisheye::initUndistortRectifyMap(K_[i], D_[i], R_[i], P_[i], size_, CV_32FC1, map_x_[i],
                                           map_y_[i]);
    else
      cv::initUndistortRectifyMap(K_[i], D_[i], R_[i], P_[i], size_, CV_32FC1, map_x_[i],
                                  map_y_[i]);
  }
}

std::optional<Rectifier> Rectifier::create(const StereoModel& model, cv::Size image_size,
                                           std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<Rectifier> {
    if (why) *why = what;
    return std::nullopt;
  };
  if (image_size.width <= 0 || image_size.height <= 0)
    return fail("stereo model: image size " + std::to_string(image_size.width) + "x" +
                std::to_string(image_size.height) + " is not positive");
  if (!model.canRectify())
    return fail("stereo model: K1 D1 K2 D2 R T are needed to rectify (some are missing)");
  Rectifier out;
  out.size_ = image_size;
  if (!toDouble(model.K1, 3, 3, "K1", &out.K_[0], why) ||
      !toDouble(model.K2, 3, 3, "K2", &out.K_[1], why) ||
      !distortion(model.D1, model.distortion, "D1", &out.D_[0], why) ||
      !distortion(model.D2, model.distortion, "D2", &out.D_[1], why))
    return std::nullopt;
  out.fisheye_ = model.distortion == DistortionModel::Equidistant;
  cv::Mat R, T;
  if (!relativePose(model, &R, &T, why)) return std::nullopt;
  try {
    if (!out.computeRectification(model, R, T, why) ||
        !checkRectifiedProjections(out.P_[0], out.P_[1], why))
      return std::nullopt;
    out.computeMaps();
  } catch (const cv::Exception& e) {
    return fail(std::string("stereo model: OpenCV rejected it: ") + e.what());
  }
  std::string bad;
  if (!out.rectifiedRig().isValid(&bad)) return fail("stereo model: rectified rig: " + bad);
  return out;
}

void Rectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_out,
                        cv::Mat* right_out) const {
  cv::remap(left, *left_out, map_x_[0], map_y_[0], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, *right_out, map_x_[1], map_y_[1], cv::INTER_LINEAR, cv::BORDER_CONSTANT);
}

template <typename Point>
void Rectifier::undistort(int i, const std::vector<Point>& raw, std::vector<Point>* rect) const {
  if (fisheye_)
    cv::fisheye::undistortPoints(raw, *rect, K_[i], D_[i], R_[i], P_[i], kUndistortCriteria);
  else
    cv::undistortPoints(raw, *rect, K_[i], D_[i], R_[i], P_[i], kUndistortCriteria);
}

StereoRig rigFromProjections(const cv::Mat& P1, const cv::Mat& P2, cv::Size image_size) {
  StereoRig rig;
  rig.image_width = image_size.width;
  rig.image_height = image_size.height;
  rig.focal_px = P1.at<double>(0, 0);
  rig.cx = P1.at<double>(0, 2) + 0.5;  // OpenCV pixel centres at i, nbv's at i + 0.5
  rig.cy = P1.at<double>(1, 2) + 0.5;
  rig.baseline_m = std::abs(P2.at<double>(0, 3) / P2.at<double>(0, 0));
  return rig;
}

// create() refused P2(0,3) / f >= 0, so |P2(0,3) / f| is -P2(0,3) / f.
StereoRig Rectifier::rectifiedRig() const {
  return rigFromProjections(P_[0], P_[1], size_);
}

cv::Point2d Rectifier::rawToRectified(Eye eye, cv::Point2d raw_px) const {
  const int i = eyeIndex(eye);
  std::vector<cv::Point2d> src{raw_px - cv::Point2d(0.5, 0.5)}, dst;
  undistort(i, src, &dst);
  return dst[0] + cv::Point2d(0.5, 0.5);
}

void Rectifier::rawToRectifiedCv(Eye eye, const std::vector<cv::Point2f>& raw,
                                 std::vector<cv::Point2f>* rect) const {
  undistort(eyeIndex(eye), raw, rect);
}

cv::Point2d Rectifier::rectifiedToRaw(Eye eye, cv::Point2d rect_px) const {
  const int i = eyeIndex(eye);
  const cv::Matx33d P(P_[i](cv::Rect(0, 0, 3, 3)));
  const cv::Matx33d R(R_[i]);
  const cv::Vec3d ray = R.t() * (P.inv() * cv::Vec3d(rect_px.x - 0.5, rect_px.y - 0.5, 1.0));
  std::vector<cv::Point3d> obj{cv::Point3d(ray[0], ray[1], ray[2])};
  std::vector<cv::Point2d> img;
  if (fisheye_)
    cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K_[i], D_[i]);
  else
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K_[i], D_[i], img);
  return img[0] + cv::Point2d(0.5, 0.5);
}

}  // namespace nbv
