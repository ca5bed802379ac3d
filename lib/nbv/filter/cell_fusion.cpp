#include "nbv/filter/cell_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace nbv {
namespace {
// Vertices closer than this are merged (metres); far below any set the rig can resolve.
constexpr double kMergeTol = 1e-12;

/// Camera-frame half-plane n . p <= k to global coordinates relative to `origin`.
HalfPlane toGlobal(const Pose2& pose, const Mat2& R, const Vec2& n_cam, double k,
                   const Vec2& origin) {
  const Vec2 n = R * n_cam;
  return HalfPlane::fromUnnormalized(n, k + n.dot(pose.r - origin));
}
}  // namespace

bool CellOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  if (!(margin_px >= 0.0) || !std::isfinite(margin_px))
    msg << kCellMargin << " must be >= 0, got " << margin_px << " px";
  else if (!(max_range_m > 0.0) || !std::isfinite(max_range_m))
    msg << "cell max range must be positive, got " << max_range_m;
  else if (max_vertices < 5)
    msg << "cell vertex cap must be >= 5, got " << max_vertices;
  else if (history < 1)
    msg << "cell history must be >= 1, got " << history;
  else if (!(recovery_widen_px > 0.0))
    msg << "cell recovery widening must be positive, got " << recovery_widen_px;
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

CellConstraints cellConstraints(const StereoRig& rig, const Pose2& pose, double u_left,
                                double u_right, double margin_px, double max_range_m,
                                const Vec2& origin) {
  return cellConstraints(rig, pose, pose.R_CtoG(), u_left, u_right, margin_px, max_range_m, origin);
}

CellConstraints cellConstraints(const StereoRig& rig, const Pose2& pose, const Mat2& R,
                                double u_left, double u_right, double margin_px, double max_range_m,
                                const Vec2& origin) {
  const double f = rig.focal_px, hb = 0.5 * rig.baseline_m, cx = rig.cx;
  const double iL = std::floor(u_left), iR = std::floor(u_right);
  const double l0 = iL - margin_px - cx, l1 = iL + 1.0 + margin_px - cx;
  const double r0 = iR - margin_px - cx, r1 = iR + 1.0 + margin_px - cx;
  CellConstraints c;
  c.planes[0] = toGlobal(pose, R, Vec2(-f, l0), f * hb, origin);   // u_L >= iL - m
  c.planes[1] = toGlobal(pose, R, Vec2(f, -l1), -f * hb, origin);  // u_L <= iL + 1 + m
  c.planes[2] = toGlobal(pose, R, Vec2(-f, r0), -f * hb, origin);  // u_R >= iR - m
  c.planes[3] = toGlobal(pose, R, Vec2(f, -r1), f * hb, origin);   // u_R <= iR + 1 + m
  // Disparity u_L - u_R = f b / z over the cell: in (l0 - r1, l1 - r0).
  const double d_min = l0 - r1, d_max = l1 - r0;
  c.z_near = d_max > 0.0 ? 2.0 * f * hb / d_max : 0.0;
  if (d_min > 0.0) {
    c.z_far = 2.0 * f * hb / d_min;
  } else {
    c.z_far = max_range_m;
    c.far_bounded = true;
    c.planes[4] = toGlobal(pose, R, Vec2(0.0, 1.0), max_range_m, origin);  // z <= max range
    c.count = 5;
  }
  return c;
}

ConvexPolygon cellPolygon(const StereoRig& rig, const Pose2& pose, double u_left, double u_right,
                          double margin_px, double max_range_m, const Vec2& origin,
                          bool* far_bounded) {
  const CellConstraints c =
      cellConstraints(rig, pose, u_left, u_right, margin_px, max_range_m, origin);
  if (far_bounded) *far_bounded = c.far_bounded;
  if (!(c.z_near > 0.0) || !(c.z_far > c.z_near)) return ConvexPolygon();
  const double f = rig.focal_px, b = rig.baseline_m;
  const double l0 = std::floor(u_left) - margin_px - rig.cx, l1 = l0 + 1.0 + 2.0 * margin_px;
  const double r0 = std::floor(u_right) - margin_px - rig.cx, r1 = r0 + 1.0 + 2.0 * margin_px;
  // The point on left column l at depth z: x = z l / f - b/2.
  auto at = [&](double z, double l) {
    return Vec2(pose.toGlobal(Vec2(z * l / f - 0.5 * b, z)) - origin);
  };
  // Left column l meets right column r at disparity D = l - r: z = f b / D.
  auto meet = [&](double l, double r) { return at(f * b / (l - r), l); };
  if (!c.far_bounded)
    return ConvexPolygon({meet(l0, r0), meet(l0, r1), meet(l1, r1), meet(l1, r0)});
  // Far side open: the left wedge between z_near and the far bound, cut by the right wedge.
  ConvexPolygon poly({at(c.z_near, l0), at(c.z_near, l1), at(c.z_far, l1), at(c.z_far, l0)});
  for (int i = 2; i < 4 && !poly.empty(); ++i) poly.clip(c.planes[i], kMergeTol);
  return poly;
}

CellConstraints sharedCellConstraints(const StereoRig& rig, const Pose2& pose, const Mat2& R,
                                      double u_left, double u_right, double m, const Mat2& C,
                                      double max_range_m, const Vec2& origin) {
  const double f = rig.focal_px, hb = 0.5 * rig.baseline_m, cx = rig.cx;
  const double iL = std::floor(u_left), iR = std::floor(u_right);
  const double L0 = iL - m, L1 = iL + 1.0 + m, R0 = iR - m, R1 = iR + 1.0 + m;
  // (C2): h(n) = max over the widened pixel square of n.u, plus the ellipse's support.
  auto support = [&](double a, double c) {
    const double square = (a > 0 ? a * L1 : a * L0) + (c > 0 ? c * R1 : c * R0);
    const double e = a * a * C(0, 0) + 2.0 * a * c * C(0, 1) + c * c * C(1, 1);
    return square + std::sqrt(std::max(e, 0.0));
  };
  static constexpr double kDirs[8][2] = {{-1, 0}, {1, 0},   {0, -1}, {0, 1},
                                         {1, 1},  {-1, -1}, {1, -1}, {-1, 1}};
  CellConstraints out;
  out.count = 0;
  for (const auto& d : kDirs) {
    const double a = d[0], c = d[1];
    out.planes[out.count++] = toGlobal(pose, R, Vec2(f * (a + c), (a + c) * cx - support(a, c)),
                                       -f * hb * (a - c), origin);
  }
  const double d_max = support(1, -1), d_min = -support(-1, 1);
  out.z_near = d_max > 0.0 ? 2.0 * f * hb / d_max : 0.0;
  if (d_min > 0.0) {
    out.z_far = 2.0 * f * hb / d_min;
  } else {
    out.z_far = max_range_m;
    out.far_bounded = true;
    out.planes[out.count++] = toGlobal(pose, R, Vec2(0.0, 1.0), max_range_m, origin);
  }
  return out;
}

ConvexPolygon sharedCellPolygon(const StereoRig& rig, const Pose2& pose, double u_left,
                                double u_right, double margin_px, const Mat2& C, double max_range_m,
                                const Vec2& origin) {
  const CellConstraints c = sharedCellConstraints(rig, pose, pose.R_CtoG(), u_left, u_right,
                                                  margin_px, C, max_range_m, origin);
  if (!(c.z_near > 0.0) || !(c.z_far > c.z_near)) return ConvexPolygon();
  const double f = rig.focal_px, b = rig.baseline_m;
  // The left wedge's columns (planes 0 and 1) between the near and far depths, cut by the rest.
  const double iL = std::floor(u_left);
  const double l0 = iL - margin_px - std::sqrt(C(0, 0)) - rig.cx;
  const double l1 = iL + 1.0 + margin_px + std::sqrt(C(0, 0)) - rig.cx;
  auto at = [&](double z, double l) {
    return Vec2(pose.toGlobal(Vec2(z * l / f - 0.5 * b, z)) - origin);
  };
  ConvexPolygon poly({at(c.z_near, l0), at(c.z_near, l1), at(c.z_far, l1), at(c.z_far, l0)});
  for (int i = 2; i < c.count && !poly.empty(); ++i) poly.clip(c.planes[i], kMergeTol);
  return poly;
}

ConvexPolygon CellFusion::recordPolygon(const Target& t, const Record& r) const {
  if (r.shared)
    return sharedCellPolygon(rig_, r.pose, r.u_left, r.u_right, t.margin_px, r.C, opt_.max_range_m,
                             t.origin);
  return cellPolygon(rig_, r.pose, r.u_left, r.u_right, t.margin_px, opt_.max_range_m, t.origin);
}

bool CellFusion::cut(Target& t, const Record& r, ConvexPolygon* poly) const {
  const CellConstraints c =
      r.shared ? sharedCellConstraints(rig_, r.pose, r.pose.R_CtoG(), r.u_left, r.u_right,
                                       t.margin_px, r.C, opt_.max_range_m, t.origin)
               : cellConstraints(rig_, r.pose, r.u_left, r.u_right, t.margin_px, opt_.max_range_m,
                                 t.origin);
  for (int i = 0; i < c.count; ++i) {
    poly->clip(c.planes[i], kMergeTol);
    if (poly->empty()) return false;
  }
  return true;
}

int CellFusion::rebuild(Target& t) const {
  // Greedy, in both orders: newest first and oldest first; each cell that would empty the set
  // is skipped. The order that keeps more cells wins (a single outlier, old or new, is dropped).
  auto greedy = [&](auto first, auto last, ConvexPolygon* out) {
    ConvexPolygon poly = recordPolygon(t, *first);
    int kept = poly.empty() ? 0 : 1;
    for (auto it = std::next(first); it != last && !poly.empty(); ++it) {
      ConvexPolygon trial = poly;
      if (cut(t, *it, &trial)) {
        poly = std::move(trial);
        ++kept;
      }
    }
    *out = std::move(poly);
    return kept;
  };
  ConvexPolygon newest, oldest;
  const int kept_new = greedy(t.history.rbegin(), t.history.rend(), &newest);
  const int kept_old = greedy(t.history.begin(), t.history.end(), &oldest);
  t.poly = kept_old > kept_new ? std::move(oldest) : std::move(newest);
  return static_cast<int>(t.history.size()) - std::max(kept_new, kept_old);
}

const Mat2& CellFusion::rotationOf(const Pose2& pose) {
  if (!rotation_valid_ || pose.theta != rotation_theta_) {
    rotation_ = pose.R_CtoG();
    rotation_theta_ = pose.theta;
    rotation_valid_ = true;
  }
  return rotation_;
}

const TargetEstimate& CellFusion::update(int id, const Observation& obs) {
  auto [it, is_new] = targets_.try_emplace(id);
  Target& t = it->second;
  Record rec{obs.pose, obs.m.u_left, obs.m.u_right};
  if (shared_ && obs.shared) {
    // (C2): C = k^2 H Sigma_c H^T, the k-sigma ellipse of the shared column shift.
    const double k = shared_errors_.cell_sigma;
    rec.shared = true;
    rec.C = k * k * sharedCovariance(obs.H_shared, shared_var_);
    rec.C = 0.5 * (rec.C + rec.C.transpose());
    t.shared = true;
    t.C = rec.C;
  }
  TargetEstimate& est = estimates_[id];
  bool changed = true;
  const double margin = is_new ? opt_.margin_px : t.margin_px;
  const Vec2& origin = is_new ? obs.m.x_G : t.origin;
  const CellConstraints c =
      rec.shared ? sharedCellConstraints(rig_, rec.pose, rotationOf(rec.pose), rec.u_left,
                                         rec.u_right, margin, rec.C, opt_.max_range_m, origin)
                 : cellConstraints(rig_, rec.pose, rotationOf(rec.pose), rec.u_left, rec.u_right,
                                   margin, opt_.max_range_m, origin);
  if (c.far_bounded) ++t.far_bounded;
  t.history.push_back(rec);
  if (static_cast<int>(t.history.size()) > opt_.history) t.history.pop_front();
  if (is_new) {
    t.origin = obs.m.x_G;
    t.margin_px = opt_.margin_px;
    t.poly = recordPolygon(t, rec);
  } else {
    changed = false;
    for (int i = 0; i < c.count && !t.poly.empty(); ++i)
      changed = t.poly.clip(c.planes[i], kMergeTol) || changed;
  }
  // Empty: rebuild from the recent cells; when more than one of them disagrees (the margin is
  // too narrow for this target's detector error rather than one outlier), widen and rebuild.
  if (t.poly.empty()) {
    ++t.recoveries;
    changed = true;
    if (rebuild(t) > 1) {
      t.margin_px += opt_.recovery_widen_px;
      rebuild(t);
    }
  }
  for (int tries = 0; t.poly.empty(); ++tries) {
    t.margin_px += opt_.recovery_widen_px;
    rebuild(t);
    if (t.poly.empty() && tries >= 64) {
      // The newest cell alone stays empty (max range below its near side): fall back to the
      // 3-sigma box of the triangulated measurement so that a set is still reported.
      const Vec2 h(3.0 * std::sqrt(obs.m.U_G(0, 0)), 3.0 * std::sqrt(obs.m.U_G(1, 1)));
      const Vec2 x = obs.m.x_G - t.origin;
      t.poly = ConvexPolygon(
          {x - h, Vec2(x.x() + h.x(), x.y() - h.y()), x + h, Vec2(x.x() - h.x(), x.y() + h.y())});
    }
  }
  if (changed) {
    t.poly.capVertices(opt_.max_vertices);
    Vec2 centroid;
    t.poly.moments(&centroid, &est.cov);
    est.mean = t.origin + centroid;
  }
  ++est.updates;
  return est;
}

std::optional<Mat2> CellFusion::predictCovariance(int id, const Pose2& pose) const {
  return predictCovarianceAt(id, pose, pose.R_CtoG());
}

std::optional<Mat2> CellFusion::predictCovarianceAt(int id, const Pose2& pose,
                                                    const Mat2& R) const {
  const auto it = targets_.find(id);
  if (it == targets_.end() || it->second.poly.empty()) return std::nullopt;
  const Target& t = it->second;
  const TargetEstimate& est = estimates_.at(id);
  // The columns of the set's vertices from `pose`.
  double lo[2], hi[2];
  if (!columnSpan(rig_, pose, R, t.poly.vertices(), t.origin, lo, hi)) return std::nullopt;
  const double iL0 = std::floor(lo[0]), iL1 = std::floor(hi[0]);
  const double iR0 = std::floor(lo[1]), iR1 = std::floor(hi[1]);
  // One cell holds the whole set: (C1) has the one term Cov(S), the estimate's covariance.
  if (iL0 == iL1 && iR0 == iR1) return est.cov;
  if (iL1 - iL0 >= kMaxPredictionColumns || iR1 - iR0 >= kMaxPredictionColumns) {
    // The set is wide against the pixels: Lemma 2.1 with a uniform pixel's variance.
    const Vec2 p = R.transpose() * (est.mean - pose.r);  // Pose2::toCamera
    if (!(p.y() > 0.0)) return std::nullopt;
    const double s = std::sqrt(1.0 / 12.0);
    return fusedCovariance(est.cov, R * covarianceAt(rig_, PixelNoise{s, s}, p) * R.transpose());
  }
  const double area = t.poly.area();
  if (!(area > 0.0)) return est.cov;
  Mat2 expected = Mat2::Zero();
  double weight_sum = 0.0;
  ConvexPolygon strip, piece, post_strip, post;
  for (double iL = iL0; iL <= iL1; iL += 1.0) {
    // The left column's two planes (planes[0], [1]) depend on iL alone: the set is clipped by them
    // once per column, then by each right column's planes, in the order cellPolygon's planes
    // have (so every cell's piece is the one clipping the set by all its planes would give).
    const double uL = iL + 0.5;
    const CellConstraints cl =
        cellConstraints(rig_, pose, R, uL, iR0 + 0.5, 0.0, opt_.max_range_m, t.origin);
    strip = t.poly;
    for (int k = 0; k < 2 && !strip.empty(); ++k) strip.clip(cl.planes[k], kMergeTol);
    if (strip.empty()) continue;
    const bool widen = t.margin_px > 0.0 || t.shared;
    if (widen) {
      const CellConstraints clw =
          t.shared ? sharedCellConstraints(rig_, pose, R, uL, iR0 + 0.5, t.margin_px, t.C,
                                           opt_.max_range_m, t.origin)
                   : cellConstraints(rig_, pose, R, uL, iR0 + 0.5, t.margin_px, opt_.max_range_m,
                                     t.origin);
      post_strip = t.poly;
      for (int k = 0; k < 2 && !post_strip.empty(); ++k) post_strip.clip(clw.planes[k], kMergeTol);
    }
    for (double iR = iR0; iR <= iR1; iR += 1.0) {
      // Column centres: the cell of (iL, iR) exactly (margin 0) and widened.
      const double uR = iR + 0.5;
      const CellConstraints c =
          cellConstraints(rig_, pose, R, uL, uR, 0.0, opt_.max_range_m, t.origin);
      piece = strip;
      for (int k = 2; k < c.count && !piece.empty(); ++k) piece.clip(c.planes[k], kMergeTol);
      if (piece.empty()) continue;
      const double w = piece.area() / area;
      if (!(w > 0.0)) continue;
      if (widen) {
        const CellConstraints cw =
            t.shared
                ? sharedCellConstraints(rig_, pose, R, uL, uR, t.margin_px, t.C, opt_.max_range_m,
                                        t.origin)
                : cellConstraints(rig_, pose, R, uL, uR, t.margin_px, opt_.max_range_m, t.origin);
        post = post_strip;
        for (int k = 2; k < cw.count && !post.empty(); ++k) post.clip(cw.planes[k], kMergeTol);
      } else {
        post = piece;
      }
      Vec2 centroid;
      Mat2 cov;
      post.moments(&centroid, &cov);
      expected += w * cov;  // (C1)
      weight_sum += w;
    }
  }
  if (!(weight_sum > 0.0)) return est.cov;
  return Mat2(expected / weight_sum);
}

std::optional<TargetSet> CellFusion::setOf(int id) const {
  const auto it = targets_.find(id);
  if (it == targets_.end()) return std::nullopt;
  const Target& t = it->second;
  TargetSet s;
  s.polygon = t.poly.vertices();
  for (Vec2& p : s.polygon) p += t.origin;
  s.area_m2 = t.poly.area();
  s.empty_recoveries = t.recoveries;
  s.far_bounded = t.far_bounded;
  s.margin_px = t.margin_px;
  return s;
}

}  // namespace nbv
