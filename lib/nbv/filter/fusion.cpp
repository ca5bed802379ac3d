#include "nbv/filter/fusion.hpp"

#include <limits>
#include <sstream>

#include "nbv/filter/cell_fusion.hpp"
#include "nbv/filter/convex_polygon.hpp"
#include "nbv/filter/subpixel_fusion.hpp"

namespace nbv {

const char* toString(Fusion f) {
  switch (f) {
    case Fusion::Kalman:
      return "kalman";
    case Fusion::Cells:
      return "cells";
    case Fusion::Subpixel:
      return "subpixel";
  }
  return "?";
}

std::optional<Fusion> parseFusion(const std::string& name) {
  if (name == "kalman") return Fusion::Kalman;
  if (name == "cells") return Fusion::Cells;
  if (name == "subpixel") return Fusion::Subpixel;
  return std::nullopt;
}

std::optional<std::vector<Fusion>> parseFusions(const std::string& list, std::string* why) {
  std::vector<Fusion> out;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const auto f = parseFusion(name);
    if (!f) {
      if (why) *why = "unknown fusion '" + name + "' (kalman, cells, subpixel)";
      return std::nullopt;
    }
    for (Fusion g : out)
      if (g == *f) {
        if (why) *why = "fusion '" + name + "' given twice";
        return std::nullopt;
      }
    out.push_back(*f);
  }
  if (out.empty()) {
    if (why) *why = "no fusion given";
    return std::nullopt;
  }
  return out;
}

bool TargetSet::contains(const Vec2& x, double tol) const {
  return ConvexPolygon(polygon).contains(x, tol);
}

const TargetEstimate& KalmanFusion::update(int id, const Observation& obs) {
  TargetEstimate& est = estimates_[id];
  est = fuse(est, obs.m.x_G, obs.m.U_G);
  return est;
}

std::optional<Mat2> KalmanFusion::predictCovariance(int id, const Pose2& pose) const {
  const TargetEstimate* e = find(id);
  if (!e) return std::nullopt;
  const Vec2 p = pose.toCamera(e->mean);
  if (!(p.y() > 0.0)) return std::nullopt;
  const Mat2 R = pose.R_CtoG();
  return fusedCovariance(e->cov, R * covarianceAt(rig_, noise_, p) * R.transpose());  // eq. (8)
}

double nees(const Vec2& e, const Mat2& P) {
  const double det = P(0, 0) * P(1, 1) - P(0, 1) * P(1, 0);
  if (!(P(0, 0) > 0.0) || !(det > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  // P^-1 = [[p11, -p01], [-p10, p00]] / det
  return (P(1, 1) * e.x() * e.x() - (P(0, 1) + P(1, 0)) * e.x() * e.y() + P(0, 0) * e.y() * e.y()) /
         det;
}

std::unique_ptr<FusionMap> makeFusion(Fusion f, const StereoRig& rig, const CellOptions& cells,
                                      const DetectorNoise& noise, const PixelNoise& pixel) {
  if (f == Fusion::Cells) return std::make_unique<CellFusion>(rig, cells);
  if (f == Fusion::Subpixel) return std::make_unique<SubpixelFusionMap>(rig, noise);
  return std::make_unique<KalmanFusion>(rig, pixel);
}

}  // namespace nbv
