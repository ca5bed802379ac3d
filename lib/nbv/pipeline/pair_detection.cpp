#include "nbv/pipeline/pair_detection.hpp"

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "nbv/io/image_file.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/pipeline/session.hpp"

namespace nbv {

Pose2 rigFramePose() {
  // R(pi/2) = [[1, 0], [0, 1]]: x_global = p_cam.
  return Pose2{Vec2::Zero(), 0.5 * kPi};
}

std::optional<cv::Mat> readDetectionImage(const std::string& path, std::string* why) {
  // The one image reader: the header (any name) is checked against kMaxFramePixels first.
  const auto header = readImageHeader(path, why);
  if (!header) return std::nullopt;
  // A JPEG is decoded to its luma (Y) channel directly, as the AprilTag library's own reader
  // does, rather than to colour and back (which rounds twice and moves corners by 0.1-0.2 px).
  const bool jpeg = header->format == "JPEG";
  return readImage(path, why, jpeg ? cv::IMREAD_GRAYSCALE : cv::IMREAD_UNCHANGED);
}

namespace {

// Both images as 8-bit grey of the rig's size; *note says what was converted.
bool prepareImages(const cv::Mat& left, const cv::Mat& right, const StereoRig& raw, cv::Mat* gl,
                   cv::Mat* gr, std::string* note, std::string* why) {
  const cv::Mat* in[2] = {&left, &right};
  cv::Mat* out[2] = {gl, gr};
  const char* names[2] = {"left", "right"};
  for (int i = 0; i < 2; ++i) {
    if (in[i]->cols != raw.image_width || in[i]->rows != raw.image_height) {
      if (why)
        *why = std::string("the ") + names[i] + " image is " + std::to_string(in[i]->cols) + "x" +
               std::to_string(in[i]->rows) + ", the rig's images " +
               std::to_string(raw.image_width) + "x" + std::to_string(raw.image_height);
      return false;
    }
    std::string conv;
    const auto g = toGray8(*in[i], &conv);
    if (!g) {
      if (why) *why = std::string("the ") + names[i] + " image: " + conv;
      return false;
    }
    *out[i] = *g;
    if (note->empty()) *note = conv;
  }
  return true;
}

}  // namespace

std::optional<PairDetection> detectStereoPair(const cv::Mat& left, const cv::Mat& right,
                                              const RigFile& rig_file,
                                              const PairDetectionOptions& o, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  PairDetection out;
  const StereoRig& raw = rig_file.rig;
  if (!raw.isValid(why)) return std::nullopt;
  cv::Mat gl, gr;
  if (!prepareImages(left, right, raw, &gl, &gr, &out.conversion, why)) return std::nullopt;
  out.rig = raw;
  if (rig_file.model && rig_file.model->canRectify()) {
    const auto rect =
        Rectifier::create(*rig_file.model, cv::Size(raw.image_width, raw.image_height), why);
    if (!rect) return std::nullopt;
    rect->rectify(gl, gr, &out.left, &out.right);
    out.rig = rect->rectifiedRig();
    out.rectified = true;
  } else {
    out.left = gl;
    out.right = gr;
  }
  CellOptions cells;
  cells.margin_px = o.cell_margin_px;
  if (!cells.isValid(why) || !o.detector_noise.isValid(why)) return std::nullopt;
  const auto detector = AprilTagDetector::create(o.detector, why);
  if (!detector) return std::nullopt;
  out.detections_left = detector->detect(out.left);
  out.detections_right = detector->detect(out.right);
  const Pose2 pose = rigFramePose();
  out.result = associate(out.detections_left, out.detections_right, out.rig, o.noise, pose,
                         o.known_ids ? &*o.known_ids : nullptr, o.detector.min_decision_margin,
                         o.detector.min_border_px);
  std::vector<std::unique_ptr<FusionMap>> fusions;
  const bool shared = o.shared.active();
  for (Fusion f : {Fusion::Kalman, Fusion::Cells, Fusion::Subpixel}) {
    fusions.push_back(makeFusion(f, out.rig, cells, o.detector_noise));
    if (shared) fusions.back()->setSharedErrors(o.shared, out.rig);
  }
  for (const TagMeasurement& m : out.result.measurements) {
    PairTag t;
    t.measurement = m;
    // As a session observes it: one frame, in the rig frame (no odometry).
    const Observation obs = observationOf(out.rig, pose, pose.R_CtoG(), m, 0, shared, nullptr);
    for (const auto& f : fusions) {
      const TargetEstimate& e = f->update(m.id, obs);
      if (e.updates > 0) t.fused[f->kind()] = e;
    }
    out.tags.push_back(std::move(t));
  }
  return out;
}

}  // namespace nbv
