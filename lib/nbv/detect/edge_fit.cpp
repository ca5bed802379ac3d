#include "nbv/detect/edge_fit.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace nbv {
namespace {

using Vec3 = Eigen::Vector3d;

/// Bilinear read at the continuous point (u, v) in the contract's convention (pixel i covers
/// [i, i+1), its centre at i + 0.5). False when the 2x2 neighbourhood leaves the image.
bool sample(const cv::Mat& g, double u, double v, double* out) {
  const double x = u - 0.5, y = v - 0.5;
  const double fx = std::floor(x), fy = std::floor(y);
  const int i = static_cast<int>(fx), j = static_cast<int>(fy);
  if (i < 0 || j < 0 || i + 1 >= g.cols || j + 1 >= g.rows) return false;
  const double ax = x - fx, ay = y - fy;
  const uint8_t* r0 = g.ptr<uint8_t>(j) + i;
  const uint8_t* r1 = g.ptr<uint8_t>(j + 1) + i;
  *out = (1 - ay) * ((1 - ax) * r0[0] + ax * r0[1]) + ay * ((1 - ax) * r1[0] + ax * r1[1]);
  return true;
}

/// The homogeneous line through a and b (not normalized).
Vec3 lineThrough(const cv::Point2d& a, const cv::Point2d& b) {
  return Vec3(a.x, a.y, 1.0).cross(Vec3(b.x, b.y, 1.0));
}

bool meet(const Vec3& l1, const Vec3& l2, cv::Point2d* p) {
  const Vec3 x = l1.cross(l2);
  if (!(std::abs(x.z()) > 1e-12)) return false;
  *p = cv::Point2d(x.x() / x.z(), x.y() / x.z());
  return std::isfinite(p->x) && std::isfinite(p->y);
}

/// Total least squares line through the points (homogeneous, unit normal); false under 2 points.
bool fitLine(const std::vector<cv::Point2d>& pts, Vec3* line) {
  if (pts.size() < 2) return false;
  double mx = 0, my = 0;
  for (const auto& p : pts) mx += p.x, my += p.y;
  const double n = static_cast<double>(pts.size());
  mx /= n, my /= n;
  double sxx = 0, sxy = 0, syy = 0;
  for (const auto& p : pts) {
    const double dx = p.x - mx, dy = p.y - my;
    sxx += dx * dx, sxy += dx * dy, syy += dy * dy;
  }
  // The normal is the eigenvector of the scatter's smaller eigenvalue.
  const double theta = 0.5 * std::atan2(2 * sxy, sxx - syy);  // direction of the larger one
  const double nx = -std::sin(theta), ny = std::cos(theta);
  *line = Vec3(nx, ny, -(nx * mx + ny * my));
  return true;
}

double median(std::vector<double> v) {
  const std::size_t k = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

/// The edge points of (E1) along the segment a -> b, with `outward` the unit normal pointing out
/// of the square. Empty when too few profiles are usable.
std::vector<cv::Point2d> edgePoints(const cv::Mat& g, const cv::Point2d& a, const cv::Point2d& b,
                                    const cv::Point2d& outward, double r, const EdgeFitOptions& o) {
  const cv::Point2d ab = b - a;
  const double L = std::hypot(ab.x, ab.y);
  const cv::Point2d d = ab / L;
  const int m = static_cast<int>(std::round(2 * r / o.profile_step_px));
  const double ds = 2 * r / m;
  const int quarter = std::max(1, (m + 1) / 4);
  std::vector<double> prof(static_cast<std::size_t>(m + 1));
  std::vector<cv::Point2d> pts;
  std::vector<double> contrast;
  const double margin = 2.0 + r * 0.5;  // keep the adjacent edges' blur out of the profile
  const double usable = L - 2 * margin;
  if (!(usable > 0)) return pts;
  const int count = std::clamp(static_cast<int>(usable), 2, o.max_profiles_per_edge);
  for (int j = 0; j < count; ++j) {
    const double t = margin + usable * (j + 0.5) / count;
    const cv::Point2d x0 = a + t * d;
    bool ok = true;
    for (int k = 0; k <= m && ok; ++k) {
      const cv::Point2d x = x0 + (-r + k * ds) * outward;
      ok = sample(g, x.x, x.y, &prof[static_cast<std::size_t>(k)]);
    }
    if (!ok) continue;
    double in = 0, out = 0;
    for (int k = 0; k < quarter; ++k) in += prof[static_cast<std::size_t>(k)];
    for (int k = m - quarter + 1; k <= m; ++k) out += prof[static_cast<std::size_t>(k)];
    in /= quarter, out /= quarter;
    const double c = out - in;
    if (!(std::abs(c) >= o.min_contrast)) continue;
    // (E1) by the trapezoid rule.
    double area = 0;
    for (int k = 0; k < m; ++k)
      area += 0.5 * ((out - prof[static_cast<std::size_t>(k)]) +
                     (out - prof[static_cast<std::size_t>(k + 1)]));
    const double e = -r + area * ds / c;
    if (!(e > -r && e < r)) continue;
    pts.push_back(x0 + e * outward);
    contrast.push_back(std::abs(c));
  }
  if (pts.empty()) return pts;
  // Profiles of a third of the edge's usual contrast cross something else (a glare, an edge
  // of another object): leave them out.
  const double keep = median(contrast) / 3;
  std::vector<cv::Point2d> kept;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (contrast[i] >= keep) kept.push_back(pts[i]);
  return kept;
}

/// Fits one edge's line; false when fewer than 8 points survive.
bool fitEdge(const std::vector<cv::Point2d>& pts, Vec3* line) {
  if (pts.size() < 8 || !fitLine(pts, line)) return false;
  std::vector<double> res;
  res.reserve(pts.size());
  for (const auto& p : pts) res.push_back(std::abs(line->dot(Vec3(p.x, p.y, 1.0))));
  const double cut = 3 * std::max(0.05, 1.4826 * median(res));
  std::vector<cv::Point2d> inl;
  for (std::size_t i = 0; i < pts.size(); ++i)
    if (res[i] <= cut) inl.push_back(pts[i]);
  return inl.size() >= 8 && fitLine(inl, line);
}

}  // namespace

bool fitTagEdges(const cv::Mat& gray, double bits_across, std::array<cv::Point2d, 4>* corners,
                 cv::Point2d* centre, const EdgeFitOptions& o) {
  if (gray.empty() || gray.type() != CV_8UC1 || !(bits_across >= 1)) return false;
  std::array<cv::Point2d, 4> p = *corners;
  cv::Point2d mid(0, 0);
  for (const auto& q : p) mid += q / 4.0;
  double side = 0;
  for (int k = 0; k < 4; ++k) {
    const cv::Point2d e = p[(k + 1) % 4] - p[k];
    side += std::hypot(e.x, e.y) / 4;
  }
  const double bit = side / bits_across;
  if (!(bit >= 3.0)) return false;
  const double r = std::clamp(0.6 * bit, 1.5, o.max_profile_half_width_px);
  // A second pass, about the first fit's lines, when the first moved a corner by more than a
  // quarter of r: the edge then sat off the middle of its profiles.
  for (int pass = 0; pass < 2; ++pass) {
    std::array<Vec3, 4> lines;
    for (std::size_t k = 0; k < 4; ++k) {
      const cv::Point2d& a = p[k];
      const cv::Point2d& b = p[(k + 1) % 4];
      cv::Point2d n(-(b.y - a.y), b.x - a.x);
      n /= std::hypot(n.x, n.y);
      if (n.dot(0.5 * (a + b) - mid) < 0) n = -n;
      if (!fitEdge(edgePoints(gray, a, b, n, r, o), &lines[k])) return false;
    }
    std::array<cv::Point2d, 4> q;
    double moved = 0;
    for (std::size_t k = 0; k < 4; ++k) {
      if (!meet(lines[(k + 3) % 4], lines[k], &q[k])) return false;
      moved = std::max(moved, cv::norm(q[k] - p[k]));
    }
    p = q;
    if (moved <= 0.25 * r) break;
  }
  for (int k = 0; k < 4; ++k) {
    const cv::Point2d dk = p[static_cast<std::size_t>(k)] - (*corners)[static_cast<std::size_t>(k)];
    if (!(std::hypot(dk.x, dk.y) <= o.max_corner_shift_px)) return false;
  }
  cv::Point2d c;
  if (!meet(lineThrough(p[0], p[2]), lineThrough(p[1], p[3]), &c)) return false;
  *corners = p;
  *centre = c;
  return true;
}

}  // namespace nbv
