// Convex polygons cut by half-planes: the set arithmetic of the cell (set-membership) fusion.
#pragma once

#include <vector>

#include "nbv/geometry/pose2.hpp"

namespace nbv {

/// The half-plane a . x <= c with |a| = 1 (so a . x - c is a signed distance, metres).
struct HalfPlane {
  Vec2 a = Vec2(1.0, 0.0);
  double c = 0.0;
  /// n . x <= k, normalized; n must be non-zero.
  static HalfPlane fromUnnormalized(const Vec2& n, double k) {
    const double s = n.norm();
    return {n / s, k / s};
  }
  double signedDistance(const Vec2& x) const { return a.dot(x) - c; }
};

/// A convex polygon, vertices counter-clockwise. Coordinates are whatever the caller uses (the
/// cell fusion keeps them relative to a local origin near the target, so that sets 1e-5 m wide
/// keep full precision).
class ConvexPolygon {
 public:
  ConvexPolygon() = default;
  /// The vertices, counter-clockwise (clockwise input is reversed). Empty input: the empty set.
  explicit ConvexPolygon(std::vector<Vec2> ccw);

  const std::vector<Vec2>& vertices() const { return v_; }
  bool empty() const { return v_.size() < 3; }

  /// Sutherland-Hodgman for one half-plane, O(V). Returns false when the half-plane does not
  /// cut (every vertex within it: the polygon is unchanged). After a cut the polygon may be empty
  /// (the half-plane misses it: check empty()). Vertices closer than `merge_tol` to the previous
  /// one are merged.
  bool clip(const HalfPlane& h, double merge_tol = 0.0);

  /// Caps the vertex count at max_vertices (>= 5) by an outer approximation: repeatedly removes
  /// the edge whose removal, extending its two neighbouring edges to their intersection, adds
  /// the least area. The result contains the original polygon. Returns the area added.
  double capVertices(int max_vertices);

  /// A = 1/2 sum_i (p_i x p_{i+1}) (shoelace).
  double area() const;
  /// Centroid and covariance of the uniform distribution on the polygon, by the triangle-fan
  /// (Green's theorem) formulas, with c_i = p_i x p_{i+1} about the vertex mean o:
  ///   A C = 1/6 sum_i (p_i + p_{i+1}) c_i,
  ///   A E[xx] = 1/12 sum_i c_i (x_i^2 + x_i x_{i+1} + x_{i+1}^2),   (yy alike)
  ///   A E[xy] = 1/24 sum_i c_i (x_i y_{i+1} + 2 x_i y_i + 2 x_{i+1} y_{i+1} + x_{i+1} y_i),
  ///   cov = E[p p^T] - C C^T.
  /// Degenerate polygons (zero area) give the vertex mean and a zero covariance.
  void moments(Vec2* centroid, Mat2* cov, double* area = nullptr) const;
  /// True when x lies inside or within `tol` of the polygon.
  bool contains(const Vec2& x, double tol = 0.0) const;
  /// Adds `d` to every vertex.
  void translate(const Vec2& d);

 private:
  std::vector<Vec2> v_;
  std::vector<Vec2> scratch_;  // reused by clip(): no allocation per cut once warm
};

}  // namespace nbv
