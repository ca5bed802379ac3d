// Sub-pixel fusion: per target, the static position estimated from all its observations' continuous
// columns (u_L, u_R) with the rig poses known, under the detector noise model of
// stereo/detector_noise.hpp (white + AR(1) + a bias shared by both eyes).
//
// State of target i after its k-th observation (an iterated extended Kalman filter, which is
// Gauss-Newton on the accumulated information, relinearized at every iterate):
//
//   s = [x, y, beta, c_L, c_R]^T   x, y: global position (m); beta: the slowly drifting error
//                                  shared by both eyes (px); c_e: the fast AR(1) noise of eye e
//                                  (px), all at the current frame.
//
// Prediction over g steps of the model's clock (N2): g = m / step_image_px with m the change of
// the target's image (N6) since its previous observation, at the current estimate x-, or the
// number of frames when the model has no image clock (x, y are static):
//   s <- F s,  P <- F P F^T + Qd,  F = diag(1, 1, phi_b^g, phi_L^g, phi_R^g),
//   Qd = diag(0, 0, s_b^2 (1 - phi_b^(2g)), s_c,L^2 (1 - phi_L^(2g)), s_c,R^2 (1 - phi_R^(2g))).
//
// Measurement (N1) with the known offsets removed, z = (u_L - mu_L, u_R - mu_R):
//   z = h(s) + w,  h(s) = pi(x; pose) + beta 1 + c,  w ~ N(0, diag(s_w,L^2, s_w,R^2)),
//   pi(x; pose) = (f (p_x + b/2) / p_z + cx,  f (p_x - b/2) / p_z + cx),  p = R^T (x - r),
//   H = [J_u_x, 1, I_2],  J_u_x = [[f / p_z, -f (p_x + b/2) / p_z^2],
//                                  [f / p_z, -f (p_x - b/2) / p_z^2]] R^T              (S1)
//
// Update (iterated: relinearize H and h at each iterate s_j, starting at the prediction s-):
//   K_j = P- H_j^T (H_j P- H_j^T + W)^-1,
//   s_{j+1} = s- + K_j (z - h(s_j) - H_j (s- - s_j)),                                     (S2)
//   P = (I - K H) P- (I - K H)^T + K W K^T   (Joseph form, valid for any K).
// With BiasHandling::Consider the shared error is a Schmidt consider parameter: the row of K for
// beta is zeroed, so beta is never estimated, but its variance stays in P and in the cross
// terms, and the position covariance stops shrinking as 1/N where beta dominates (it then
// shrinks only as beta decorrelates, over 1 / (1 - phi_b) frames, and as the views change). With
// Estimate, beta is a nuisance state that the motion of the rig slowly makes observable.
//
// Initialization at the first observation (flat prior on x): the noise states keep their prior
// (beta ~ N(0, s_b^2), c_e ~ N(0, s_c,e^2)) and x = T(z - beta 1 - c - w) with T the
// triangulation of eq. (1) taken to the global frame (eq. 2), linearized with A = R J_p_x:
//   x0 = T(z),  P_xx = A (s_b^2 1 1^T + diag(s_c^2 + s_w^2)) A^T,
//   P_x,beta = -A 1 s_b^2,  P_x,c = -A diag(s_c^2),  P_beta = s_b^2,  P_c = diag(s_c^2).      (S3)
//
// Prediction of a candidate view (predictCovariance): the prediction step over the image change
// from the target's last pose to the candidate pose (N6), then the update's covariance with H of
// (S1) at the current estimate,
//   P+ = P- - P- H^T (H P- H^T + W)^-1 H P-   (the Joseph form of (S2) with the optimal K)     (S4)
// so a view whose image barely differs from the last one is worth little: its correlated noise
// states beta, c_e are already known and the new columns carry only the white part's news.
//
// Shared errors (lib/doc/fusions.md, "Shared errors"; stereo/shared_errors.hpp), a Schmidt
// consider treatment: the shared parameters c ~ N(0, Sigma_c) enter the measurement as
// z = h(s) + H_c c + ..., with H_c = d(u_L, u_R)/dc of the observation. They are not estimated;
// the sensitivity of the state's error to them, S = d(s_hat - s)/dc (5 x kSharedParams), follows
//   initialization (S3):  S_x = A H_c,  S_beta = S_c = 0,
//   prediction:           S <- F S,
//   update (S2):          S <- (I - K H) S + K H_c   (the last iterate's K and H),        (S5)
// and the reported covariance is P_xx + S_x Sigma_c S_x^T. The prediction (S4) adds the same
// with K of the candidate view and H_c of the candidate at the estimate.
//
// Cost: fixed-size 5x5 algebra, a few iterations per observation: O(1), no growing batch.
#pragma once

#include <map>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "nbv/filter/fusion.hpp"
#include "nbv/filter/target_estimate.hpp"
#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/detector_noise.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// pi(x; pose) of (S1): the continuous columns (u_L, u_R) of a global point x_G seen from
/// rig_pose, and optionally J_u_x (2x2, d(u_L, u_R)/d(x, y)). std::nullopt when the point is not
/// in front of the rig (p_z <= 0).
std::optional<Vec2> projectGlobal(const StereoRig& rig, const Pose2& rig_pose, const Vec2& x_G,
                                  Mat2* J_u_x = nullptr);

/// m of (N6): how much the image of a tag of half size h at x_G changes between the rig poses a
/// and b, px. std::nullopt when x_G is not in front of either pose.
std::optional<double> imageChangePx(const StereoRig& rig, const Pose2& a, const Pose2& b,
                                    const Vec2& x_G, double half_size_m);

enum class BiasHandling { Estimate, Consider };

struct SubpixelOptions {
  /// Estimate: measured lower error (0.20 vs 0.22 mm), as many tags inside their 95% ellipse
  /// (98%) on the default + 10 random scenes (lib/doc/fusions.md).
  BiasHandling bias = BiasHandling::Estimate;
  int max_iterations = 4;       ///< Gauss-Newton iterations per update (>= 1)
  double convergence_m = 1e-9;  ///< stop iterating when the step in x is below this
  bool isValid(std::string* why) const;
};

class SubpixelFusion {
 public:
  using State = Eigen::Matrix<double, 5, 1>;
  using Cov = Eigen::Matrix<double, 5, 5>;

  /// The rig and noise must be valid (asserted: check them with isValid first).
  SubpixelFusion(const StereoRig& rig, const DetectorNoise& noise,
                 const SubpixelOptions& options = {});

  /// Fuses one observation of target `id` at frame `frame` (frames increase per target; a gap
  /// of g frames decorrelates the AR(1) noise by phi^g). Returns the estimate after the update,
  /// or nullptr with *why (the estimate, if any, unchanged) when the observation cannot be used:
  /// a value not finite, a frame not after the target's previous one, a first observation with
  /// disparity <= 0, or a target behind the rig.
  /// H_c (optional): the observation's shared sensitivity, considered when considerShared was
  /// called with an active variance (S5).
  const TargetEstimate* update(int id, int frame, const Pose2& pose, double u_left, double u_right,
                               std::string* why = nullptr, const SharedJacobian* H_c = nullptr);
  /// As above with the frame one after the target's previous observation.
  const TargetEstimate* update(int id, const Pose2& pose, double u_left, double u_right,
                               std::string* why = nullptr, const SharedJacobian* H_c = nullptr);

  const TargetEstimate* find(int id) const;
  /// (S4): the position covariance target `id` would have after one more observation (the next
  /// frame) from `pose`. std::nullopt when the target is unseen or not in front of the rig.
  /// With H_c (the candidate's shared sensitivity at the estimate) the consider part of (S5).
  std::optional<Mat2> predictCovariance(int id, const Pose2& pose,
                                        const SharedJacobian* H_c = nullptr) const;
  /// Considers the shared errors of variances diag(Sigma_c) (S5).
  void considerShared(const SharedVec& variances) {
    shared_ = true;
    shared_var_ = variances;
  }
  const std::map<int, TargetEstimate>& estimates() const { return estimates_; }
  /// The full state and covariance of a target (nullptr when unseen), for diagnostics.
  const State* state(int id) const;
  const Cov* stateCovariance(int id) const;
  std::size_t size() const { return estimates_.size(); }

  const StereoRig& rig() const { return rig_; }
  const DetectorNoise& noise() const { return noise_; }

 private:
  struct Track {
    State s = State::Zero();
    Cov P = Cov::Zero();
    int last_frame = 0;
    Pose2 last_pose;  ///< the rig's pose at the previous observation
    Eigen::Matrix<double, 5, kSharedParams> S = Eigen::Matrix<double, 5, kSharedParams>::Zero();
  };
  bool initialize(Track* t, const Pose2& pose, const Vec2& z, std::string* why) const;
  bool correct(Track* t, const Pose2& pose, const Vec2& z, std::string* why,
               const SharedJacobian* H_c) const;
  void predict(Track* t, double steps) const;
  /// H of (S1) at the state s seen from pose; false when s is not in front of the rig.
  bool linearize(const State& s, const Pose2& pose, Eigen::Matrix<double, 2, 5>* H, Vec2* h) const;
  /// The Kalman gain of (S2) for H (the bias row zeroed with BiasHandling::Consider).
  Eigen::Matrix<double, 5, 2> gain(const Cov& P, const Eigen::Matrix<double, 2, 5>& H) const;
  /// The Joseph form of (S2): (I - K H) P (I - K H)^T + K W K^T, symmetrized.
  Cov joseph(const Cov& P, const Eigen::Matrix<double, 2, 5>& H,
             const Eigen::Matrix<double, 5, 2>& K) const;
  Mat2 whiteCovariance() const;

  StereoRig rig_;
  DetectorNoise noise_;
  SubpixelOptions opt_;
  std::map<int, Track> tracks_;
  std::map<int, TargetEstimate> estimates_;
  bool shared_ = false;
  SharedVec shared_var_ = SharedVec::Zero();
};

/// SubpixelFusion behind the FusionMap interface (Fusion::Subpixel): each Observation's frame
/// (or the next one when -1), pose and continuous columns m.u_left, m.u_right; the triangulated
/// measurement is not used. An observation SubpixelFusion refuses is counted in rejected().
class SubpixelFusionMap final : public FusionMap {
 public:
  SubpixelFusionMap(const StereoRig& rig, const DetectorNoise& noise,
                    const SubpixelOptions& options = {})
      : fusion_(rig, noise, options) {}
  Fusion kind() const override { return Fusion::Subpixel; }
  const TargetEstimate& update(int id, const Observation& obs) override;
  std::optional<Mat2> predictCovariance(int id, const Pose2& pose) const override;
  const SubpixelFusion& fusion() const { return fusion_; }

 private:
  SubpixelFusion fusion_;
  bool considering_ = false;  ///< fusion_ told of the shared errors
};

}  // namespace nbv
