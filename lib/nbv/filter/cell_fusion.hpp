// The quantization-cell intersection (set membership, "consistent reconstruction"): a quantized
// pair of columns (floor(u_L), floor(u_R)) says that the target lies in the wedge between the
// rays through the edges of that pixel column of the left camera, intersected with the same
// wedge of the right camera. Each target's set is the intersection of these cells over all its
// observations: a convex polygon in the global frame. Estimate = its centroid, covariance = the
// second moment of the uniform distribution on it.
#pragma once

#include <array>
#include <deque>

#include "nbv/filter/convex_polygon.hpp"
#include "nbv/filter/fusion.hpp"

namespace nbv {

/// The half-planes of one observation's cell, in coordinates relative to `origin` (global frame).
/// Column i = floor(u) of each eye, widened to [i - m, i + 1 + m). In the camera frame (z > 0),
/// u_L = f (x + b/2) / z + cx, so for a column boundary c:
///   u_L >= c  <=>  -f x + (c - cx) z <= f b / 2,      u_L <= c  <=>  f x - (c - cx) z <= -f b / 2,
///   u_R >= c  <=>  -f x + (c - cx) z <= -f b / 2,     u_R <= c  <=>  f x - (c - cx) z <= f b / 2,
/// and n . p_cam <= k with p_cam = R^T (x_G - r) is (R n) . (x_G - o) <= k + (R n) . (r - o).
/// The two wedges meet in a bounded quadrilateral while the widened disparity range stays
/// positive, d - 1 - 2m > 0 (d = floor(u_L) - floor(u_R)); otherwise a fifth half-plane bounds
/// the depth, z <= max_range_m, and far_bounded is set.
struct CellConstraints {
  std::array<HalfPlane, 9> planes;
  int count = 4;
  bool far_bounded = false;
  double z_near = 0.0, z_far = 0.0;  ///< depth range of the cell (camera frame)
};
CellConstraints cellConstraints(const StereoRig& rig, const Pose2& pose, double u_left,
                                double u_right, double margin_px, double max_range_m,
                                const Vec2& origin);
/// The same with pose.R_CtoG() given (R_CtoG): one rotation for every cell of a view.
CellConstraints cellConstraints(const StereoRig& rig, const Pose2& pose, const Mat2& R_CtoG,
                                double u_left, double u_right, double margin_px, double max_range_m,
                                const Vec2& origin);

/// The cell widened by the shared errors (lib/doc/fusions.md, "Shared errors", (C2)): the pixel
/// square [iL - m, iL + 1 + m) x [iR - m, iR + 1 + m) in column space (u_L, u_R), Minkowski-added
/// to the ellipse {v : v^T C^-1 v <= 1} of the shared column shift (C = k^2 H Sigma_c H^T), and
/// bounded by its support in 8 directions n = (a, c) (the axes and the diagonals):
///   a u_L + c u_R <= h(n) = max_square n.u + sqrt(n^T C n).
/// In the camera frame (z > 0) each is the half-plane
///   f (a + c) x + ((a + c) cx - h(n)) z <= -f (b/2) (a - c),
/// so the widened cell is a convex polygon of up to 8 sides (and the far bound, z <= max_range_m,
/// when the disparity's lower support -h(-1, 1) is not positive). With C = 0 the diagonals are
/// redundant and the cell is cellConstraints' widened by m.
CellConstraints sharedCellConstraints(const StereoRig& rig, const Pose2& pose, const Mat2& R_CtoG,
                                      double u_left, double u_right, double margin_px,
                                      const Mat2& C, double max_range_m, const Vec2& origin);
/// The polygon of sharedCellConstraints (relative to `origin`; empty when it has no positive
/// disparity range).
ConvexPolygon sharedCellPolygon(const StereoRig& rig, const Pose2& pose, double u_left,
                                double u_right, double margin_px, const Mat2& C, double max_range_m,
                                const Vec2& origin);

/// The cell of one observation alone as a polygon relative to `origin` (empty when the
/// columns give no positive disparity range).
ConvexPolygon cellPolygon(const StereoRig& rig, const Pose2& pose, double u_left, double u_right,
                          double margin_px, double max_range_m, const Vec2& origin,
                          bool* far_bounded = nullptr);

/// Per-target cell intersection.
/// Prediction (predictCovariance). From a candidate pose the columns' pixel boundaries partition
/// the plane into cells C_ij (left column i, right column j); the truth, uniform in the set S,
/// lies in C_ij with probability |S n C_ij| / |S|, and that observation would leave
/// S n C_ij widened by the margin (C+_ij). The predicted covariance is the expectation
///   E[P+] = sum_ij |S n C_ij| / |S| Cov(S n C+_ij)                                        (C1)
/// (Cov: the uniform second moment). A view whose cell holds the whole set predicts Cov(S): no
/// gain, however close the view is to the last ones. E[P+] is continuous in the pose (the cell
/// boundaries move continuously across S). When S spans more than kMaxPredictionColumns columns
/// in an eye, (C1) falls back to Lemma 2.1 with the uniform pixel's variance 1/12 px^2 in eq. (7).
/// With shared errors (FusionMap::setSharedErrors) every cell is widened by the shared column
/// shift (sharedCellConstraints, C = k^2 H Sigma_c H^T with k = SharedErrors::cell_sigma): the
/// shift is common to every frame, so the cells of all frames, each widened by its own k-sigma
/// shift, still meet around the truth whenever the shared parameters lie inside their k-sigma
/// ellipsoid. The prediction's widened cells (C+_ij) use the target's latest C.
/// An empty intersection (detector error beyond the margin, a wrong association) is counted and
/// recovered: the set is rebuilt from the target's most recent `history` cells greedily, newest
/// first and oldest first, skipping every cell that would empty it, and the order that keeps more
/// cells wins (so one outlier, old or new, is dropped). When more than one cell had to be skipped
/// the margin is too narrow for this target: it is widened by recovery_widen_px (for good) and the
/// set rebuilt again. An empty set is never reported.
class CellFusion final : public FusionMap {
 public:
  CellFusion(const StereoRig& rig, const CellOptions& options) : rig_(rig), opt_(options) {}
  Fusion kind() const override { return Fusion::Cells; }
  const TargetEstimate& update(int id, const Observation& obs) override;
  std::optional<TargetSet> setOf(int id) const override;
  std::optional<Mat2> predictCovariance(int id, const Pose2& pose) const override;
  std::optional<Mat2> predictCovarianceAt(int id, const Pose2& pose,
                                          const Mat2& R_CtoG) const override;
  /// Columns per eye beyond which (C1) falls back to the Gaussian approximation.
  static constexpr int kMaxPredictionColumns = 12;

 private:
  struct Record {
    Pose2 pose;
    double u_left, u_right;
    bool shared = false;  // widened by the shared column shift C
    Mat2 C = Mat2::Zero();
  };
  struct Target {
    Vec2 origin = Vec2::Zero();  // the first triangulated position: coordinates are relative
    ConvexPolygon poly;
    bool shared = false;  // the latest observation's shared column shift
    Mat2 C = Mat2::Zero();
    double margin_px = 0.0;
    int recoveries = 0, far_bounded = 0;
    std::deque<Record> history;  // newest at the back
  };
  bool cut(Target& t, const Record& r, ConvexPolygon* poly) const;
  /// The cell of a record alone (cellPolygon, or sharedCellPolygon when it is widened).
  ConvexPolygon recordPolygon(const Target& t, const Record& r) const;
  int rebuild(Target& t) const;  // returns the cells it had to skip
  /// pose.R_CtoG() of the last update's pose: the targets of one frame share it.
  const Mat2& rotationOf(const Pose2& pose);
  StereoRig rig_;
  CellOptions opt_;
  std::map<int, Target> targets_;
  double rotation_theta_ = 0.0;
  bool rotation_valid_ = false;
  Mat2 rotation_ = Mat2::Identity();
};

}  // namespace nbv
