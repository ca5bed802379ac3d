#include "nbv/pipeline/session_frame.hpp"

#include <cstdio>

#include "nbv/viz/frame.hpp"

namespace nbv {

std::vector<viz::TagAnnotation> tagAnnotations(const std::vector<TagDetection>& detections,
                                               const StereoFrameResult& result,
                                               const StereoRig& rig) {
  std::vector<viz::TagAnnotation> out;
  for (const TagDetection& d : detections) {
    viz::TagAnnotation a;
    a.id = d.id;
    a.corners = d.corners;
    a.centre = d.centre;
    a.x_quantized = quantize(d.centre.x) - rig.cx;
    a.accepted = false;
    for (const TagMeasurement& m : result.measurements)
      if (m.id == d.id) a.accepted = true;
    for (const Rejection& r : result.rejections)
      if (r.id == d.id) a.note = toString(r.reason);
    out.push_back(a);
  }
  return out;
}

cv::Mat composeSessionFrame(const SessionFrameView& v, std::optional<viz::Bounds>* bounds) {
  const Pose2& pose = v.pose;
  const int frame = v.frame;
  const StereoFrameResult& result = *v.result;
  const std::map<int, Vec2>& truth = *v.truth;
  const std::map<int, TargetEstimate>& estimates = v.fusion->estimates();
  auto annotations = [&](const std::vector<TagDetection>& dets) {
    return tagAnnotations(dets, result, *v.rig);
  };
  if (!*bounds) {
    std::vector<Vec2> pts{pose.r};
    for (const auto& [id, x] : truth) pts.push_back(x);
    for (const auto& [id, e] : estimates) pts.push_back(e.mean);
    *bounds = viz::boundsOf(pts, 0.4);
  }
  viz::TopDownMap map(**bounds, 700, 700);
  map.drawGrid();
  map.drawPath(*v.path, viz::colors::kBlue);
  map.drawCamera(pose, *v.rig, 0.4, viz::colors::kGray);
  for (const auto& [id, x] : truth) map.drawTrueTarget(x, viz::colors::kBlack);
  // Each target's set (the cells, dashed) beside the 3-sigma ellipse of the fusion in use;
  // those too small for the map's scale again in zoomed insets.
  std::vector<viz::TargetInset> insets;
  for (const auto& [id, e] : estimates) {
    viz::TargetInset in{"tag " + std::to_string(id), {}, e.mean, e.cov, std::nullopt};
    if (const auto set = v.cells ? v.cells->setOf(id) : std::nullopt) {
      in.set = set->polygon;
      map.drawPolygon(set->polygon, viz::colors::kPurple, true, 1);
    }
    const auto t = truth.find(id);
    if (t != truth.end()) in.truth = t->second;
    insets.push_back(std::move(in));
  }
  map.drawEstimates(estimates, 3.0, viz::colors::kRed, true);
  viz::drawZoomInsets(map, insets, 3.0, viz::colors::kPurple, viz::colors::kRed);
  if (v.plan)
    map.drawPoint(pose.toGlobal(v.plan->p_nbv), viz::colors::kGreen, viz::Marker::Diamond, 10);
  map.drawTitle("frame " + std::to_string(frame));
  map.drawLegend({{"trajectory", viz::colors::kBlue},
                  {"true target", viz::colors::kBlack, false, false, viz::Marker::Cross},
                  {std::string("estimate, 3 sigma (") + toString(v.fusion->kind()) + ")",
                   viz::colors::kRed, false, false, viz::Marker::Plus},
                  {"set (cells)", viz::colors::kPurple, true, true},
                  {"next best view", viz::colors::kGreen, false, false, viz::Marker::Diamond}});
  map.drawScaleBar();
  char caption[256];
  std::snprintf(caption, sizeof caption,
                "frame %d  pose (%.4f, %.4f, %.4f)  tags %zu  rejected %zu  distance %.4f m", frame,
                pose.r.x(), pose.r.y(), pose.theta, result.measurements.size(),
                result.rejections.size(), v.distance_m);
  return viz::composeFrame(viz::annotateImage(*v.left, annotations(*v.left_detections)),
                           viz::annotateImage(*v.right, annotations(*v.right_detections)),
                           map.image(), caption, 2400);
}

}  // namespace nbv
