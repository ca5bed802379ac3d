// The fusions behind one interface: the paper's Kalman filter (eq. 3-6), the quantization-cell
// intersection (set membership) and the sub-pixel fusion of the continuous columns
// (filter/subpixel_fusion.hpp). Each keeps one estimate per target id, updated from one
// observation at a time. Each also predicts what one more observation from a candidate pose would
// leave of a target's covariance (predictCovariance): the planner's h of eq. (8) for that fusion.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nbv/filter/target_estimate.hpp"
#include "nbv/stereo/detector_noise.hpp"
#include "nbv/stereo/shared_errors.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

enum class Fusion { Kalman, Cells, Subpixel };

const char* toString(Fusion f);
std::optional<Fusion> parseFusion(const std::string& name);
/// Parses "kalman,cells,subpixel"; on an unknown or repeated name std::nullopt and *why names it.
std::optional<std::vector<Fusion>> parseFusions(const std::string& list, std::string* why);

/// One stereo observation of one target: everything a fusion may use. The Kalman filter uses
/// the triangulated measurement (x_G, U_G); the cells use the pose and the quantized columns
/// floor(u); the sub-pixel fusion uses the frame, the pose and the continuous columns u_left,
/// u_right.
struct Observation {
  Pose2 pose;
  StereoMeasurement m;  ///< m.u_left, m.u_right: the continuous (detected) columns
  /// Frame number (increasing per target; the sub-pixel fusion's noise decorrelates over the
  /// gap). -1: one frame after the target's previous observation.
  int frame = -1;
  /// With shared errors (FusionMap::setSharedErrors): H = d(u_L, u_R)/dc of this observation
  /// (columnSensitivity), used only when `shared` is true.
  bool shared = false;
  SharedJacobian H_shared = SharedJacobian::Zero();
};

/// The set of a set-membership fusion, in global coordinates.
struct TargetSet {
  std::vector<Vec2> polygon;  ///< counter-clockwise vertices
  double area_m2 = 0.0;
  int empty_recoveries = 0;  ///< times the intersection came out empty and was rebuilt
  int far_bounded = 0;       ///< observations whose far side was bounded by max range
  double margin_px = 0.0;    ///< the margin in use (widened by recoveries)
  /// True when x lies inside or within tol (metres) of the polygon.
  bool contains(const Vec2& x, double tol = 1e-10) const;
};

/// Options of the cell fusion.
/// How CellOptions::isValid names the cell margin (margin_px) in its messages: the phrase an
/// application can follow with the option that sets it.
constexpr const char* kCellMargin = "the cell margin";

struct CellOptions {
  /// The cell of column i is [i - m, i + 1 + m): m = 0 for exact quantization (point
  /// simulator); rendered/recorded frames need the detector's error.
  double margin_px = 0.0;
  /// Far bound (camera-frame depth, metres) where the widened disparity range reaches 0.
  double max_range_m = 50.0;
  int max_vertices = 12;  ///< vertex cap (outer approximation beyond it)
  int history = 16;       ///< recent cells kept per target for rebuilding after an empty set
  double recovery_widen_px = 0.1;  ///< margin added when a recovery finds it too narrow
  bool isValid(std::string* why = nullptr) const;
};

/// Per-target estimates of one fusion, keyed by target id.
class FusionMap {
 public:
  virtual ~FusionMap() = default;
  virtual Fusion kind() const = 0;
  /// Fuses one observation of target `id`; returns its estimate afterwards.
  /// A fusion that cannot use an observation (sub-pixel: see SubpixelFusion::update) leaves the
  /// estimate unchanged, counts it in rejected() and returns the estimate as it was (updates = 0
  /// for a target not yet estimated).
  virtual const TargetEstimate& update(int id, const Observation& obs) = 0;
  /// Observations this fusion could not use, and why the last one was refused ("" when none).
  int rejected() const { return rejected_; }
  const std::string& lastRejection() const { return last_rejection_; }
  const TargetEstimate* find(int id) const {
    const auto it = estimates_.find(id);
    return it == estimates_.end() ? nullptr : &it->second;
  }
  const std::map<int, TargetEstimate>& estimates() const { return estimates_; }
  bool empty() const { return estimates_.empty(); }
  std::size_t size() const { return estimates_.size(); }
  /// The set of target `id` (set-membership fusions), std::nullopt otherwise.
  virtual std::optional<TargetSet> setOf(int /*id*/) const { return std::nullopt; }
  /// What one more observation of target `id` from the rig pose `pose` would leave of its
  /// covariance, as this fusion would fuse it (the h of eq. 8 is its trace): kalman, Lemma 2.1
  /// with eq. (7) at the estimate; cells, the expected second moment of the set cut by the cell
  /// the truth would fall in; subpixel, its filter's covariance after the noise states evolve over
  /// the image change to `pose`. std::nullopt when the target is unknown or its estimate is not
  /// in front of the rig at `pose`.
  virtual std::optional<Mat2> predictCovariance(int id, const Pose2& pose) const = 0;
  /// predictCovariance with pose.R_CtoG() given (R_CtoG), for many targets at one pose; the
  /// result is the same. The default ignores R_CtoG.
  virtual std::optional<Mat2> predictCovarianceAt(int id, const Pose2& pose,
                                                  const Mat2& /*R_CtoG*/) const {
    return predictCovariance(id, pose);
  }
  /// Considers the shared errors (stereo/shared_errors.hpp) from now on: observations with
  /// `shared` set carry their H, and every estimate's covariance is P + S Sigma_c S^T. Without
  /// a call (or with none active) the fusion is today's, bit for bit.
  void setSharedErrors(const SharedErrors& shared, const StereoRig& rig) {
    shared_rig_ = rig;
    shared_ = shared.active();
    shared_errors_ = shared;
    shared_var_ = shared.variances();
  }
  bool considersShared() const { return shared_; }
  /// The odometry pose's sensitivity at `pose`, the pose of the latest observations: the
  /// predictions from a candidate pose advance it by the step to the candidate.
  void setPoseSensitivity(const Pose2& pose, const PoseSensitivity& G) {
    sens_pose_ = pose;
    sens_ = G;
  }

 protected:
  /// H of a candidate view of the global point x from `pose` (R its rotation); false when x is
  /// not in front of it.
  bool candidateSensitivity(const Pose2& pose, const Mat2& R, const Vec2& x,
                            SharedJacobian* H) const;
  bool shared_ = false;
  StereoRig shared_rig_;
  SharedErrors shared_errors_;
  SharedVec shared_var_ = SharedVec::Zero();
  Pose2 sens_pose_;
  PoseSensitivity sens_;
  std::map<int, TargetEstimate> estimates_;
  int rejected_ = 0;
  std::string last_rejection_;
};

/// The paper's filter: eq. (3)-(6) on (x_G, U_G), exactly as fuse(). Its prediction is eq. (8):
/// (U^-1 + (R U_cam(p) R^T)^-1)^-1 with U_cam of eq. (7) at the estimate's camera-frame position
/// p, for the rig and pixel noise it was made with.
///
/// With shared errors (K1, K2 of lib/doc/fusions.md) it keeps per target the pixel-noise
/// covariance P (eq. 3-6 as above) and the sensitivity S = d x_hat / dc (2 x kSharedParams):
///   first observation:  P = U_G,  S = J_c;   then, with W = P (P + U_G)^-1,
///   S <- (I - W) S + W J_c,   J_c = R J_p_x H (the measurement's position sensitivity),   (K1)
/// and reports U = P + S Sigma_c S^T. The prediction is eq. (8) for P and (K1) with J_c of the
/// candidate view at the estimate (the odometry's G advanced to the candidate):             (K2)
///   U+ = (P^-1 + U_m^-1)^-1 + S+ Sigma_c S+^T.
class KalmanFusion final : public FusionMap {
 public:
  KalmanFusion() = default;
  KalmanFusion(const StereoRig& rig, const PixelNoise& noise) : rig_(rig), noise_(noise) {}
  Fusion kind() const override { return Fusion::Kalman; }
  const TargetEstimate& update(int id, const Observation& obs) override;
  std::optional<Mat2> predictCovariance(int id, const Pose2& pose) const override;

 private:
  struct Shared {
    Mat2 P = Mat2::Zero();
    SharedJacobian S = SharedJacobian::Zero();
  };
  StereoRig rig_;
  PixelNoise noise_;
  std::map<int, Shared> shared_state_;
};

/// Normalized estimation error squared, e^T P^-1 e (2 DOF: chi-square mean 2, 97.5% bound
/// kNeesBound); NaN when P is not positive definite.
double nees(const Vec2& error, const Mat2& P);
/// NEES above this lies outside the 97.5% chi-square(2) ellipse.
constexpr double kNeesBound = 7.38;

/// The fusion `f` on `rig`: cells with `cells`, sub-pixel with the detector noise `noise` (the
/// rig and noise must be valid: check them with isValid first); kalman predicts with the pixel
/// noise `pixel` of eq. (7).
std::unique_ptr<FusionMap> makeFusion(Fusion f, const StereoRig& rig, const CellOptions& cells,
                                      const DetectorNoise& noise = DetectorNoise{},
                                      const PixelNoise& pixel = PixelNoise{});

}  // namespace nbv
