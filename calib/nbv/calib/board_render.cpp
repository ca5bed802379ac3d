#include "nbv/calib/board_render.hpp"

#include "nbv/sim/split_mix64.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

namespace nbv::calib {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

cv::Matx33d rotX(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
cv::Matx33d rotY(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
cv::Matx33d rotZ(double a) {
  const double c = std::cos(a), s = std::sin(a);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

// Point in the eye's camera frame: X_eye = R X_board + p - c_eye, c_eye = (eyeOffset, 0, 0).
cv::Vec3d toEye(const StereoRig& rig, const BoardPose& pose, Eye eye, const cv::Point3d& X) {
  cv::Vec3d p = pose.R_BtoRig * cv::Vec3d(X.x, X.y, X.z) + pose.p_BinRig;
  p[0] -= eyeOffset(rig, eye);
  return p;
}

}  // namespace

bool RenderOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (supersample < 1 || supersample > 16)
    return fail("supersample must be in 1..16 (got " + std::to_string(supersample) + ")");
  if (!std::isfinite(k1) || !std::isfinite(k2) || std::abs(k1) > 0.5 || std::abs(k2) > 0.5)
    return fail("distortion k1, k2 must be mild, |k| <= 0.5 (got " + std::to_string(k1) + ", " +
                std::to_string(k2) + ")");
  if (!(noise_sigma >= 0.0)) return fail("noise sigma must be >= 0");
  return true;
}

cv::Matx33d cameraMatrixCv(const StereoRig& rig) {
  return {rig.focal_px, 0, rig.cx - 0.5, 0, rig.focal_px, rig.cy - 0.5, 0, 0, 1};
}

bool projectBoardPoint(const StereoRig& rig, const BoardPose& pose, Eye eye,
                       const cv::Point3d& X_board, cv::Point2d* px) {
  const cv::Vec3d p = toEye(rig, pose, eye, X_board);
  if (!(p[2] > 1e-6)) return false;
  const cv::Matx33d K = cameraMatrixCv(rig);
  *px = cv::Point2d(K(0, 0) * p[0] / p[2] + K(0, 2), K(1, 1) * p[1] / p[2] + K(1, 2));
  return true;
}

cv::Mat renderBoardEye(const StereoRig& rig, const BoardSpec& board, const BoardPose& pose, Eye eye,
                       const RenderOptions& options) {
  const int S = std::max(1, options.supersample);
  const cv::Size size(rig.image_width, rig.image_height);
  const bool distorted = options.k1 != 0.0 || options.k2 != 0.0;
  // Ideal image at S x resolution on a canvas with a margin (barrel distortion shows more than
  // the pinhole image). Low-resolution OpenCV coordinate u maps to S (u + 0.5) - 0.5 + margin.
  const int margin = !distorted ? 0
                     : options.k1 < 0.0 || options.k2 < 0.0
                         ? S * std::max(size.width, size.height) / 4
                         : 2 * S;
  cv::Mat hi(size.height * S + 2 * margin, size.width * S + 2 * margin, CV_8UC1,
             cv::Scalar(options.background));
  auto toHi = [&](double u) { return S * (u + 0.5) - 0.5 + margin; };
  drawBoard(hi, board, [&](const cv::Point2d& b, cv::Point2d* px) {
    cv::Point2d u;
    if (!projectBoardPoint(rig, pose, eye, cv::Point3d(b.x, b.y, 0.0), &u)) return false;
    *px = cv::Point2d(toHi(u.x), toHi(u.y));
    return true;
  });
  cv::Mat out;
  if (!distorted) {
    cv::resize(hi, out, size, 0, 0, cv::INTER_AREA);
  } else {
    // Each output pixel averages S x S samples; a sample at distorted normalized coordinate
    // (xd, yd) shows the ideal point (x, y) with (xd, yd) = (x, y) (1 + k1 r^2 + k2 r^4),
    // r^2 = x^2 + y^2, inverted by fixed-point iteration (converges for mild distortion).
    // The inverse is computed at pixel centres; a sample at offset o from its centre uses the
    // first-order expansion ideal(u + o) = ideal(u) + J o (J by central differences), whose
    // error is far below 1e-3 px for mild distortion.
    const cv::Matx33d K = cameraMatrixCv(rig);
    const double f = K(0, 0), cx = K(0, 2), cy = K(1, 2);
    cv::Mat ix(size, CV_64FC1), iy(size, CV_64FC1);  // ideal low-res OpenCV coordinates
    for (int v = 0; v < size.height; ++v) {
      double* px = ix.ptr<double>(v);
      double* py = iy.ptr<double>(v);
      for (int u = 0; u < size.width; ++u) {
        const double xd = (u - cx) / f, yd = (v - cy) / f;
        double x = xd, y = yd;
        for (int it = 0; it < 20; ++it) {
          const double r2 = x * x + y * y;
          const double g = 1.0 + options.k1 * r2 + options.k2 * r2 * r2;
          x = xd / g;
          y = yd / g;
        }
        px[u] = f * x + cx;
        py[u] = f * y + cy;
      }
    }
    // Jacobian of the ideal position by central (one-sided at the border) differences.
    cv::Mat jxu, jxv, jyu, jyv;
    cv::Sobel(ix, jxu, CV_64F, 1, 0, 1, 0.5, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(ix, jxv, CV_64F, 0, 1, 1, 0.5, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(iy, jyu, CV_64F, 1, 0, 1, 0.5, 0.0, cv::BORDER_REPLICATE);
    cv::Sobel(iy, jyv, CV_64F, 0, 1, 1, 0.5, 0.0, cv::BORDER_REPLICATE);
    cv::Mat acc(size, CV_32FC1, cv::Scalar(0));
    cv::Mat mapx, mapy, sample;
    for (int sy = 0; sy < S; ++sy)
      for (int sx = 0; sx < S; ++sx) {
        const double ox = (sx + 0.5) / S - 0.5, oy = (sy + 0.5) / S - 0.5;
        // hi-res coordinate S (u + 0.5) - 0.5 + margin of the ideal point, as in toHi()
        cv::Mat x = ix + jxu * ox + jxv * oy, y = iy + jyu * ox + jyv * oy;
        x.convertTo(mapx, CV_32FC1, S, 0.5 * S - 0.5 + margin);
        y.convertTo(mapy, CV_32FC1, S, 0.5 * S - 0.5 + margin);
        cv::remap(hi, sample, mapx, mapy, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                  cv::Scalar(options.background));
        cv::accumulate(sample, acc);
      }
    acc.convertTo(out, CV_8UC1, 1.0 / (S * S));
  }
  if (options.noise_sigma > 0.0) {
    cv::Mat noise(size, CV_32FC1), f32;
    cv::RNG rng(options.noise_seed * 2u + static_cast<unsigned>(eyeIndex(eye)));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, options.noise_sigma);
    out.convertTo(f32, CV_32FC1);
    f32 += noise;
    f32.convertTo(out, CV_8UC1);  // saturating
  }
  return out;
}

std::vector<BoardPose> sampleBoardPoses(const StereoRig& rig, const BoardSpec& board, int count,
                                        unsigned seed, const PoseSamplerOptions& options) {
  SplitMix64 rng(seed);  // platform-stable, unlike std::uniform_real_distribution
  const cv::Rect2d area = board.printedArea();
  const cv::Point3d centre(area.x + 0.5 * area.width, area.y + 0.5 * area.height, 0.0);
  const double w = rig.image_width, h = rig.image_height;
  auto inside = [&](const cv::Point2d& p) {
    return p.x >= options.margin_px && p.y >= options.margin_px && p.x <= w - options.margin_px &&
           p.y <= h - options.margin_px;
  };
  std::vector<BoardPose> poses;
  for (int i = 0; i < count; ++i) {
    BoardPose best;
    for (int attempt = 0; attempt < 2000; ++attempt) {
      const double fill = options.fill_min + (options.fill_max - options.fill_min) * rng.uniform();
      const double z = rig.focal_px * area.width / (fill * w);
      // Alternate the dominant tilt axis and its sign so the set spans both directions.
      const double big = options.max_tilt_deg * kDeg * (0.5 + 0.5 * rng.uniform());
      const double small = options.max_tilt_deg * kDeg * (rng.uniform() - 0.5) * 0.6;
      const double sign = (i / 2) % 2 == 0 ? 1.0 : -1.0;
      const double ax = (i % 2 == 0) ? sign * big : small;
      const double ay = (i % 2 == 0) ? small : sign * big;
      const double roll = options.max_roll_deg * kDeg * (2.0 * rng.uniform() - 1.0);
      BoardPose pose;
      pose.R_BtoRig = rotZ(roll) * rotX(ax) * rotY(ay);
      const double half_x = 0.5 * w * z / rig.focal_px, half_y = 0.5 * h * z / rig.focal_px;
      const cv::Vec3d target((2.0 * rng.uniform() - 1.0) * 0.4 * half_x,
                             (2.0 * rng.uniform() - 1.0) * 0.4 * half_y, z);
      pose.p_BinRig = target - pose.R_BtoRig * cv::Vec3d(centre.x, centre.y, centre.z);
      // Visibility: the printed corners (whole board) or enough board points in both eyes.
      bool ok = true;
      if (options.min_visible >= 1.0) {
        const cv::Point3d corners[4] = {{area.x, area.y, 0},
                                        {area.x + area.width, area.y, 0},
                                        {area.x + area.width, area.y + area.height, 0},
                                        {area.x, area.y + area.height, 0}};
        for (Eye eye : kEyes)
          for (const auto& c : corners) {
            cv::Point2d px;
            ok = ok && projectBoardPoint(rig, pose, eye, c, &px) && inside(px);
          }
      } else {
        int seen = 0;
        for (int k = 0; k < board.pointCount(); ++k) {
          cv::Point2d pl, pr;
          if (projectBoardPoint(rig, pose, Eye::Left, board.point(k), &pl) && inside(pl) &&
              projectBoardPoint(rig, pose, Eye::Right, board.point(k), &pr) && inside(pr))
            ++seen;
        }
        ok = seen >= options.min_visible * board.pointCount();
      }
      best = pose;
      if (ok) break;
    }
    poses.push_back(best);
  }
  return poses;
}

}  // namespace nbv::calib
