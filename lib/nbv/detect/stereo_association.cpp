#include "nbv/detect/stereo_association.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace nbv {

const char* toString(RejectReason reason) {
  switch (reason) {
    case RejectReason::OneImageOnly:
      return "one_image_only";
    case RejectReason::NonPositiveDisparity:
      return "non_positive_disparity";
    case RejectReason::DuplicateId:
      return "duplicate_id";
    case RejectReason::UnknownId:
      return "unknown_id";
    case RejectReason::AtImageBorder:
      return "at_image_border";
    case RejectReason::LowMargin:
      return "low_margin";
    case RejectReason::OverlapsTag:
      return "overlaps_tag";
  }
  return "unknown_reason";
}

StereoFrameResult associate(const std::vector<TagDetection>& left,
                            const std::vector<TagDetection>& right, const StereoRig& rig,
                            const PixelNoise& noise, const Pose2& pose,
                            const std::vector<int>* known_ids, double min_decision_margin,
                            double min_border_px) {
  // How far a detection's nearest corner is inside its margin: the corners' distance to the
  // image's edge (pixel i covers [i, i+1)) less the tag's white border (one bit, an eighth of the
  // black square's side for tag36h11), which the detector needs to see whole.
  auto border = [&](const TagDetection& d) {
    double b = std::numeric_limits<double>::infinity(), side = 0.0;
    for (std::size_t k = 0; k < d.corners.size(); ++k) {
      const cv::Point2d& c = d.corners[k];
      b = std::min({b, c.x, c.y, rig.image_width - c.x, rig.image_height - c.y});
      side += cv::norm(d.corners[(k + 1) % d.corners.size()] - c) / 4.0;
    }
    return b - side / 8.0;
  };

  // A detection's quad scaled about its centre (1: the black square; 1.25: with its white
  // border, half the black square plus an eighth of its side being 5/4 of half the side), each
  // corner pushed out by `pad` px more.
  auto quad = [](const TagDetection& d, double scale, double pad) {
    std::vector<cv::Point2f> q;
    for (const cv::Point2d& c : d.corners) {
      const cv::Point2d v = c - d.centre;
      const double n = cv::norm(v);
      q.emplace_back(d.centre + v * (scale + (n > 0.0 ? pad / n : 0.0)));
    }
    return q;
  };
  auto meets = [](const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
    std::vector<cv::Point2f> common;  // convex quads; nothing without corners (zero area)
    return cv::contourArea(a) > 0.0 && cv::contourArea(b) > 0.0 &&
           cv::intersectConvexConvex(a, b, common, true) > 0.0;
  };
  std::map<int, std::vector<const TagDetection*>> by_id_left, by_id_right;
  std::map<int, bool> ids;
  for (const auto& d : left) by_id_left[d.id].push_back(&d), ids[d.id] = true;
  for (const auto& d : right) by_id_right[d.id].push_back(&d), ids[d.id] = true;

  StereoFrameResult out;
  auto reject = [&](int id, RejectReason r, const std::string& detail) {
    out.rejections.push_back({id, r, detail});
  };
  for (const auto& entry : ids) {
    const int id = entry.first;
    const auto& L = by_id_left[id];
    const auto& R = by_id_right[id];
    std::ostringstream msg;
    if (L.size() > 1 || R.size() > 1) {
      msg << "tag " << id << " detected " << L.size() << " times in the left image and " << R.size()
          << " times in the right image";
      reject(id, RejectReason::DuplicateId, msg.str());
      continue;
    }
    if (known_ids && std::find(known_ids->begin(), known_ids->end(), id) == known_ids->end()) {
      msg << "tag " << id << " is not in the scene";
      reject(id, RejectReason::UnknownId, msg.str());
      continue;
    }
    if (L.empty() || R.empty()) {
      msg << "tag " << id << " seen in the " << (L.empty() ? "right" : "left") << " image only";
      reject(id, RejectReason::OneImageOnly, msg.str());
      continue;
    }
    const TagDetection& dl = *L.front();
    const TagDetection& dr = *R.front();
    if (dl.decision_margin < min_decision_margin || dr.decision_margin < min_decision_margin) {
      msg << "tag " << id << " decision margin " << dl.decision_margin << " (left), "
          << dr.decision_margin << " (right) below " << min_decision_margin;
      reject(id, RejectReason::LowMargin, msg.str());
      continue;
    }
    if (min_border_px > 0.0 && (border(dl) < min_border_px || border(dr) < min_border_px)) {
      msg << "tag " << id << "'s white border within " << min_border_px
          << " px of the image edge (left " << border(dl) << " px, right " << border(dr) << " px)";
      reject(id, RejectReason::AtImageBorder, msg.str());
      continue;
    }
    // Another tag (its white border included) within min_border_px of this one's black square,
    // whose edges the detector fits, in either image, unless this one is the nearer of the two
    // (the larger disparity, both seen once in both images): the nearer tag is whole, the
    // farther one may be partly hidden.
    const double disparity = dl.centre.x - dr.centre.x;
    auto hider = [&](const TagDetection& d, const std::vector<TagDetection>& image,
                     const char* eye) -> std::string {
      const std::vector<cv::Point2f> mine = quad(d, 1.0, min_border_px);
      for (const TagDetection& o : image) {
        if (&o == &d || !meets(mine, quad(o, 1.25, 0.0))) continue;
        const auto& ol = by_id_left[o.id];
        const auto& orr = by_id_right[o.id];
        if (ol.size() == 1 && orr.size() == 1 &&
            disparity > ol.front()->centre.x - orr.front()->centre.x)
          continue;  // in front of it
        return "tag " + std::to_string(o.id) + " meets tag " + std::to_string(id) +
               "'s black square in the " + eye + " image and is not behind it";
      }
      return "";
    };
    std::string hidden = hider(dl, left, "left");
    if (hidden.empty()) hidden = hider(dr, right, "right");
    if (!hidden.empty()) {
      reject(id, RejectReason::OverlapsTag, hidden);
      continue;
    }
    std::string why;
    auto m = measureColumns(rig, noise, pose, dl.centre.x, dr.centre.x, &why);
    if (!m) {
      reject(id, RejectReason::NonPositiveDisparity, "tag " + std::to_string(id) + ": " + why);
      continue;
    }
    out.measurements.push_back({id, dl, dr, *m});
  }
  return out;
}

StereoFrameResult measureStereoPair(const AprilTagDetector& detector, const cv::Mat& left,
                                    const cv::Mat& right, const StereoRig& rig,
                                    const PixelNoise& noise, const Pose2& pose,
                                    const std::vector<int>* known_ids) {
  return associate(detector.detect(left), detector.detect(right), rig, noise, pose, known_ids,
                   detector.options().min_decision_margin);
}

}  // namespace nbv
