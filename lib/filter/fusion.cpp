#include "filter/fusion.hpp"

#include <sstream>

#include "filter/cell_fusion.hpp"
#include "filter/convex_polygon.hpp"

namespace nbv {

const char* toString(Fusion f) {
  switch (f) {
    case Fusion::Kalman:
      return "kalman";
    case Fusion::Cells:
      return "cells";
  }
  return "?";
}

std::optional<Fusion> parseFusion(const std::string& name) {
  if (name == "kalman") return Fusion::Kalman;
  if (name == "cells") return Fusion::Cells;
  return std::nullopt;
}

std::optional<std::vector<Fusion>> parseFusions(const std::string& list, std::string* why) {
  std::vector<Fusion> out;
  std::stringstream ss(list);
  std::string name;
  while (std::getline(ss, name, ',')) {
    const auto f = parseFusion(name);
    if (!f) {
      if (why) *why = "unknown fusion '" + name + "' (kalman, cells)";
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

std::unique_ptr<FusionMap> makeFusion(Fusion f, const StereoRig& rig, const CellOptions& cells) {
  if (f == Fusion::Cells) return std::make_unique<CellFusion>(rig, cells);
  return std::make_unique<KalmanFusion>();
}

}  // namespace nbv
