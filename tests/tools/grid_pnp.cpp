// nbv-grid-pnp: the independent reference of .ci/real-data's EuRoC check. A Kalibr aprilgrid's
// known geometry (tag ids row by row from the grid's origin, ROWSxCOLS tags of SIZE m with
// spacing ratio SPACING) fitted by PnP (cv::solvePnP) to the tag corners detected in the left
// image, rectified as `nbv replay` rectifies it with the same rig; each tag's centre then taken
// into nbv's rig frame (the midpoint of the eyes, x right, z forward) and into the ground plane at
// the origin pose, the frame of replay's est_x, est_y.
//   nbv-grid-pnp LEFT.png RIGHT.png --rig RIG [--family F] [--border-bits B] [--rows R]
//                [--cols C] [--tag-size M] [--spacing S]
// stdout: tag_id,ref_x,ref_y,cam_x,cam_y,cam_z (cam: the rectified left camera's frame, m);
// stderr: the fit's reprojection RMS and the corner order chosen. Exit 1 on a failure.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/geometry/pose2.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/rig_file.hpp"

namespace {

int usage(const std::string& why) {
  std::cerr << "nbv-grid-pnp: " << why
            << "\nusage: nbv-grid-pnp LEFT.png RIGHT.png --rig RIG [--family F] "
               "[--border-bits B] [--rows R] [--cols C] [--tag-size M] [--spacing S]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> pos;
  std::string rig_path, family = "tag36h11";
  int border_bits = 2, rows = 6, cols = 6;
  double tag = 0.088, spacing = 0.3;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) return "";
      return argv[++i];
    };
    if (a == "--rig")
      rig_path = value();
    else if (a == "--family")
      family = value();
    else if (a == "--border-bits")
      border_bits = std::atoi(value().c_str());
    else if (a == "--rows")
      rows = std::atoi(value().c_str());
    else if (a == "--cols")
      cols = std::atoi(value().c_str());
    else if (a == "--tag-size")
      tag = std::atof(value().c_str());
    else if (a == "--spacing")
      spacing = std::atof(value().c_str());
    else
      pos.push_back(a);
  }
  if (pos.size() != 2 || rig_path.empty()) return usage("give LEFT.png RIGHT.png and --rig");
  std::string why;
  const auto rf = nbv::loadRigFile(rig_path, &why);
  if (!rf) return usage(why);
  cv::Mat left = cv::imread(pos[0], cv::IMREAD_GRAYSCALE);
  cv::Mat right = cv::imread(pos[1], cv::IMREAD_GRAYSCALE);
  if (left.empty() || right.empty()) return usage("cannot read the images");
  nbv::StereoRig rig = rf->rig;
  if (rf->model && rf->model->canRectify()) {
    const auto rect = nbv::Rectifier::create(*rf->model, left.size(), &why);
    if (!rect) return usage(why);
    cv::Mat l, r;
    rect->rectify(left, right, &l, &r);
    left = l;
    rig = rect->rectifiedRig();
  }
  nbv::DetectorOptions d;
  d.family = family;
  d.border_bits = border_bits;
  const auto det = nbv::AprilTagDetector::create(d, &why);
  if (!det) return usage(why);
  const auto tags = det->detect(left);
  // Kalibr's layout (GridCalibrationTargetAprilgrid): tag k at row k / cols, column k % cols,
  // its corners at (x0, y0), (x0 + s, y0), (x0 + s, y0 + s), (x0, y0 + s) with
  // x0 = column * s (1 + spacing), y0 = row * s (1 + spacing), z = 0. The detector's corner order
  // is matched to that one by trying the 8 orders (4 starts, 2 directions): the right one fits at
  // a fraction of a pixel, the others by many pixels.
  const double pitch = tag * (1.0 + spacing);
  const double off[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::vector<const nbv::TagDetection*> used;
  for (const auto& t : tags)
    if (t.id >= 0 && t.id < rows * cols) used.push_back(&t);
  if (used.size() < 4) {
    std::cerr << "nbv-grid-pnp: only " << used.size() << " grid tags detected\n";
    return 1;
  }
  const cv::Matx33d K(rig.focal_px, 0, rig.cx, 0, rig.focal_px, rig.cy, 0, 0, 1);
  double best_rms = 1e300;
  cv::Vec3d best_r, best_t;
  int best_order = -1;
  for (int order = 0; order < 8; ++order) {
    std::vector<cv::Point3d> obj;
    std::vector<cv::Point2d> img;
    for (const auto* t : used) {
      const double x0 = (t->id % cols) * pitch, y0 = (t->id / cols) * pitch;
      for (int k = 0; k < 4; ++k) {
        const int j = order < 4 ? (order + k) % 4 : (order - k + 8) % 4;
        obj.emplace_back(x0 + off[j][0] * tag, y0 + off[j][1] * tag, 0.0);
        img.push_back(t->corners[k]);
      }
    }
    cv::Vec3d r, tv;
    if (!cv::solvePnP(obj, img, K, cv::noArray(), r, tv, false, cv::SOLVEPNP_ITERATIVE)) continue;
    std::vector<cv::Point2d> proj;
    cv::projectPoints(obj, r, tv, K, cv::noArray(), proj);
    double ss = 0;
    for (std::size_t i = 0; i < img.size(); ++i) {
      const cv::Point2d e = proj[i] - img[i];
      ss += e.dot(e);
    }
    const double rms = std::sqrt(ss / static_cast<double>(img.size()));
    if (tv[2] > 0 && rms < best_rms) {
      best_rms = rms;
      best_r = r;
      best_t = tv;
      best_order = order;
    }
  }
  if (best_order < 0) {
    std::cerr << "nbv-grid-pnp: no PnP fit\n";
    return 1;
  }
  cv::Matx33d R;
  cv::Rodrigues(best_r, R);
  std::printf("tag_id,ref_x,ref_y,cam_x,cam_y,cam_z\n");
  const nbv::Pose2 origin;
  for (const auto* t : used) {
    const cv::Vec3d p(((t->id % cols) + 0.5) * pitch - 0.5 * spacing * tag,
                      ((t->id / cols) + 0.5) * pitch - 0.5 * spacing * tag, 0.0);
    const cv::Vec3d c = R * p + best_t;
    // nbv's rig frame: the left eye at x = -b/2 of the rig's centre.
    const nbv::Vec2 g = origin.toGlobal(nbv::Vec2(c[0] - 0.5 * rig.baseline_m, c[2]));
    std::printf("%d,%.17g,%.17g,%.17g,%.17g,%.17g\n", t->id, g.x(), g.y(), c[0], c[1], c[2]);
  }
  std::fprintf(stderr, "nbv-grid-pnp: %zu tags, %zu corners, reprojection rms %.4f px (order %d)\n",
               used.size(), 4 * used.size(), best_rms, best_order);
  return 0;
}
