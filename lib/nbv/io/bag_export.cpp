#include "nbv/io/bag_export.hpp"

#include <map>

#include "nbv/io/csv.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/rosbag_sequence.hpp"
#include "nbv/io/sequence.hpp"

namespace nbv {
namespace {

void copyTo(const cv::Mat& m, double* out, int n) {
  cv::Mat d;
  m.convertTo(d, CV_64F);
  d = d.reshape(1, 1);
  for (int i = 0; i < n; ++i) out[i] = d.at<double>(i);
}

}  // namespace

bool cameraInfoOfRig(const RigFile& rf, CameraInfoValues* left, CameraInfoValues* right,
                     std::string* why) {
  const StereoRig& r = rf.rig;
  CameraInfoValues* cams[2] = {left, right};
  for (CameraInfoValues* c : cams) {
    *c = CameraInfoValues{};
    c->width = r.image_width;
    c->height = r.image_height;
  }
  if (!rf.model) {
    // The rectified camera itself: P = [f 0 cx 0; 0 f cy 0; 0 0 1 0] (OpenCV's pixel centres),
    // the right camera's P(0,3) = -f b.
    for (int i = 0; i < 2; ++i) {
      CameraInfoValues& c = *cams[i];
      c.distortion_model = "plumb_bob";
      c.D.assign(5, 0.0);
      const double K[9] = {r.focal_px, 0, r.cx - 0.5, 0, r.focal_px, r.cy - 0.5, 0, 0, 1};
      std::copy(K, K + 9, c.K);
      const double R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
      std::copy(R, R + 9, c.R);
      const double P[12] = {
          r.focal_px, 0,          r.cx - 0.5, i == 0 ? 0.0 : -r.focal_px * r.baseline_m,
          0,          r.focal_px, r.cy - 0.5, 0,
          0,          0,          1,          0};
      std::copy(P, P + 12, c.P);
    }
    return true;
  }
  const StereoModel& m = *rf.model;
  const auto rect = Rectifier::create(m, cv::Size(r.image_width, r.image_height), why);
  if (!rect) return false;
  for (int i = 0; i < 2; ++i) {
    CameraInfoValues& c = *cams[i];
    const cv::Mat& D = i == 0 ? m.D1 : m.D2;
    const int n = static_cast<int>(D.total());
    c.distortion_model = m.distortion == DistortionModel::Equidistant
                             ? "equidistant"
                             : (n <= 5 ? "plumb_bob" : "rational_polynomial");
    c.D.assign(static_cast<size_t>(n), 0.0);
    copyTo(D, c.D.data(), n);
    copyTo(i == 0 ? m.K1 : m.K2, c.K, 9);
    copyTo(i == 0 ? rect->R1() : rect->R2(), c.R, 9);
    copyTo(i == 0 ? rect->P1() : rect->P2(), c.P, 12);
  }
  return true;
}

bool writeSequenceBag(SequenceReader& reader, const std::string& out, int* frames, int* skipped,
                      std::string* why) {
  *frames = 0;
  *skipped = 0;
  CameraInfoValues info[2];
  if (!cameraInfoOfRig(reader.rig(), &info[0], &info[1], why)) return false;
  auto w = BagWriter::create(out, why);
  if (!w) return false;
  SequenceFrame f;
  std::string frame_why;
  for (;;) {
    const ReadStatus st = reader.next(&f, &frame_why);
    if (st == ReadStatus::End) break;
    if (st == ReadStatus::Skipped) {
      ++*skipped;
      continue;
    }
    const std::int64_t stamp =
        f.timestamp_ns ? *f.timestamp_ns : kSyntheticStampStartNs + f.index * kSyntheticPeriodNs;
    if (reader.hasPoses() && f.pose &&
        !w->writePose(kRigPoseTopic, BagPoseKind::PoseStamped, stamp, "nbv_world", "",
                      f.pose->r.x(), f.pose->r.y(), f.pose->theta, why))
      return false;
    for (int cam = 0; cam < 2; ++cam) {
      const std::string ns = "/cam" + std::to_string(cam);
      const std::string frame_id = "cam" + std::to_string(cam);
      if (!w->writeCameraInfo(ns + "/camera_info", stamp, frame_id, info[cam], why) ||
          !w->writeImage(ns + "/image_raw", stamp, frame_id, cam == 0 ? f.left : f.right, "mono8",
                         why))
        return false;
    }
    ++*frames;
  }
  return w->close(why);
}

bool writeTagsBag(const std::string& observations_csv, const std::string& out, int* poses,
                  std::string* why) {
  *poses = 0;
  auto in = csv::Reader::open(observations_csv, why);
  if (!in) return false;
  csv::Row header;
  if (!in->next(&header)) {
    if (why) *why = observations_csv + ": empty (no header)";
    return false;
  }
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < header.fields.size(); ++i) col[header.fields[i]] = i;
  for (const char* need : {"frame", "tag_id", "est_x", "est_y", "cov_xx", "cov_xy", "cov_yy"})
    if (!col.count(need)) {
      if (why) *why = observations_csv + ": no column '" + need + "' (not nbv's observations.csv)";
      return false;
    }
  auto w = BagWriter::create(out, why);
  if (!w) return false;
  csv::Row row;
  while (in->next(&row)) {
    auto field = [&](const char* name) -> const std::string& {
      static const std::string empty;
      const std::size_t i = col.at(name);
      return i < row.fields.size() ? row.fields[i] : empty;
    };
    auto where = [&](const char* name) { return in->at(row, col.at(name), &header.fields); };
    std::int64_t frame = 0, id = 0, stamp = 0;
    double v[5];
    const char* names[5] = {"est_x", "est_y", "cov_xx", "cov_xy", "cov_yy"};
    if (!csv::parseInt64(field("frame"), where("frame"), &frame, why) ||
        !csv::parseInt64(field("tag_id"), where("tag_id"), &id, why))
      return false;
    for (int k = 0; k < 5; ++k)
      if (!csv::parseDouble(field(names[k]), where(names[k]), &v[k], why)) return false;
    if (col.count("timestamp_ns") && !field("timestamp_ns").empty()) {
      if (!csv::parseInt64(field("timestamp_ns"), where("timestamp_ns"), &stamp, why)) return false;
    } else {
      stamp = kSyntheticStampStartNs + frame * kSyntheticPeriodNs;
    }
    const double position[3] = {v[0], v[1], 0.0};
    double cov[36] = {};
    cov[0] = v[2];
    cov[1] = cov[6] = v[3];
    cov[7] = v[4];
    for (int k = 2; k < 6; ++k) cov[6 * k + k] = 1e6;  // z and rotations: not estimated
    if (!w->writePoseWithCovariance("/nbv/tag_" + std::to_string(id), stamp, "nbv_world", position,
                                    cov, why))
      return false;
    ++*poses;
  }
  return w->close(why);  // a last row cut short (csv::Reader drops it) is left out
}

}  // namespace nbv
