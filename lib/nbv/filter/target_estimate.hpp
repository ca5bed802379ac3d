// Per-target Kalman fusion of global-frame position measurements (eq. 3-6, Lemma 2.1).
#pragma once

#include <map>

#include "nbv/geometry/pose2.hpp"

namespace nbv {

/// The chi-square(2) 95% bound: a target is inside its 95% ellipse when its NEES is at most this.
constexpr double kNees95 = 5.991;

/// Fused estimate of one fixed target in the global frame.
struct TargetEstimate {
  Vec2 mean = Vec2::Zero();  ///< x_hat_{i,k|k}, metres
  Mat2 cov = Mat2::Zero();   ///< U_{i,k|k}, m^2, symmetric positive definite
  int updates = 0;           ///< measurements fused so far
  /// The part of cov the shared errors make, S Sigma_c S^T (stereo/shared_errors.hpp): cov minus
  /// it is the pixel noise's part. Zero when the fusion considers no shared error.
  Mat2 cov_shared = Mat2::Zero();
};

/// Eq. (3)-(6) for a fixed target (prediction = previous estimate):
///   e = z - x_prior, S = U_prior + U_meas, W = U_prior S^-1,
///   x = x_prior + W e,  U = U_prior - W S W^T.
/// The covariance is symmetrized; it equals Lemma 2.1's (U_prior^-1 + U_meas^-1)^-1.
TargetEstimate fuse(const TargetEstimate& prior, const Vec2& z, const Mat2& U_meas);

/// Lemma 2.1, the information form: (U_prior^-1 + U_meas^-1)^-1.
Mat2 fusedCovariance(const Mat2& U_prior, const Mat2& U_meas);

/// Estimates keyed by target (tag) id. The first measurement of an id initializes it (k = 0).
class TargetMap {
 public:
  const TargetEstimate& update(int id, const Vec2& z, const Mat2& U_meas);
  const std::map<int, TargetEstimate>& estimates() const { return estimates_; }
  const TargetEstimate* find(int id) const;
  bool empty() const { return estimates_.empty(); }
  std::size_t size() const { return estimates_.size(); }

 private:
  std::map<int, TargetEstimate> estimates_;
};

}  // namespace nbv
