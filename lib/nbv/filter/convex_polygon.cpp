#include "nbv/filter/convex_polygon.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace nbv {
namespace {
double cross(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}
}  // namespace

ConvexPolygon::ConvexPolygon(std::vector<Vec2> ccw) : v_(std::move(ccw)) {
  if (v_.size() >= 3 && area() < 0.0) std::reverse(v_.begin(), v_.end());
}

bool ConvexPolygon::clip(const HalfPlane& h, double merge_tol) {
  const std::size_t n = v_.size();
  if (n == 0) return false;
  bool cuts = false;
  for (const Vec2& p : v_)
    if (h.signedDistance(p) > 0.0) {
      cuts = true;
      break;
    }
  if (!cuts) return false;
  scratch_.clear();
  auto push = [&](const Vec2& p) {
    if (!scratch_.empty() && (p - scratch_.back()).norm() <= merge_tol) return;
    scratch_.push_back(p);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2& p = v_[i];
    const Vec2& q = v_[(i + 1) % n];
    const double dp = h.signedDistance(p), dq = h.signedDistance(q);
    if (dp <= 0.0) push(p);
    // The edge crosses the boundary line: its intersection, t = dp / (dp - dq) in (0, 1).
    if ((dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0)) push(p + (dp / (dp - dq)) * (q - p));
  }
  while (scratch_.size() > 1 && (scratch_.front() - scratch_.back()).norm() <= merge_tol)
    scratch_.pop_back();
  v_.swap(scratch_);
  if (v_.size() < 3) v_.clear();
  return true;
}

double ConvexPolygon::capVertices(int max_vertices) {
  if (max_vertices < 5) max_vertices = 5;
  double added_total = 0.0;
  while (static_cast<int>(v_.size()) > max_vertices) {
    const std::size_t n = v_.size();
    double best = std::numeric_limits<double>::infinity();
    std::size_t best_i = n;
    Vec2 best_p = Vec2::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      // Remove edge (v_i, v_i+1): extend edges (v_i-1, v_i) and (v_i+1, v_i+2) to meet at P.
      const Vec2& a = v_[(i + n - 1) % n];
      const Vec2& b = v_[i];
      const Vec2& c = v_[(i + 1) % n];
      const Vec2& d = v_[(i + 2) % n];
      const Vec2 e1 = b - a, e2 = d - c;
      const double den = cross(e1, e2);
      // The extensions meet beyond the edge only when the edges turn by less than pi in total.
      if (!(den > 0.0)) continue;
      const double t = cross(c - b, e2) / den;  // P = b + t e1, t >= 0
      if (!(t >= 0.0)) continue;
      const Vec2 p = b + t * e1;
      const double added = 0.5 * std::abs(cross(p - b, c - b));
      if (added < best) {
        best = added;
        best_i = i;
        best_p = p;
      }
    }
    if (best_i == n) break;  // cannot happen for a convex polygon with >= 5 vertices
    v_[best_i] = best_p;
    v_.erase(v_.begin() + static_cast<std::ptrdiff_t>((best_i + 1) % n));
    added_total += best;
  }
  return added_total;
}

double ConvexPolygon::area() const {
  double a = 0.0;
  const std::size_t n = v_.size();
  if (n < 3) return 0.0;
  const Vec2 o = v_[0];
  for (std::size_t i = 1; i + 1 < n; ++i) a += cross(v_[i] - o, v_[i + 1] - o);
  return 0.5 * a;
}

void ConvexPolygon::moments(Vec2* centroid, Mat2* cov, double* area_out) const {
  const std::size_t n = v_.size();
  Vec2 o = Vec2::Zero();
  for (const Vec2& p : v_) o += p;
  if (n > 0) o /= static_cast<double>(n);
  double A2 = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
  Vec2 sc = Vec2::Zero();
  for (std::size_t i = 0; i < n && n >= 3; ++i) {
    const Vec2 p = v_[i] - o, q = v_[(i + 1) % n] - o;
    const double c = cross(p, q);
    A2 += c;
    sc += c * (p + q);
    sxx += c * (p.x() * p.x() + p.x() * q.x() + q.x() * q.x());
    syy += c * (p.y() * p.y() + p.y() * q.y() + q.y() * q.y());
    sxy += c * (p.x() * q.y() + 2.0 * p.x() * p.y() + 2.0 * q.x() * q.y() + q.x() * p.y());
  }
  const double A = 0.5 * A2;
  if (area_out) *area_out = A;
  if (!(A > 0.0)) {
    if (centroid) *centroid = o;
    if (cov) *cov = Mat2::Zero();
    return;
  }
  const Vec2 C = sc / (6.0 * A);
  if (centroid) *centroid = o + C;
  if (cov) {
    Mat2 E;
    E << sxx / 12.0, sxy / 24.0, sxy / 24.0, syy / 12.0;
    *cov = E / A - C * C.transpose();
  }
}

bool ConvexPolygon::contains(const Vec2& x, double tol) const {
  const std::size_t n = v_.size();
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec2 e = v_[(i + 1) % n] - v_[i];
    const double len = e.norm();
    if (!(len > 0.0)) continue;
    // Outward distance of x from edge i (counter-clockwise: the interior is on the left).
    if (-cross(e, x - v_[i]) / len > tol) return false;
  }
  return true;
}

void ConvexPolygon::translate(const Vec2& d) {
  for (Vec2& p : v_) p += d;
}

}  // namespace nbv
