#include "nbv/filter/target_estimate.hpp"

#include <Eigen/LU>

namespace nbv {

TargetEstimate fuse(const TargetEstimate& prior, const Vec2& z, const Mat2& U_meas) {
  if (prior.updates == 0) return {z, U_meas, 1};
  const Vec2 e = z - prior.mean;           // eq. (3)
  const Mat2 S = prior.cov + U_meas;       // eq. (4)
  const Mat2 W = prior.cov * S.inverse();  // gain
  TargetEstimate out;
  out.mean = prior.mean + W * e;                     // eq. (5)
  const Mat2 U = prior.cov - W * S * W.transpose();  // eq. (6)
  out.cov = 0.5 * (U + U.transpose());
  out.updates = prior.updates + 1;
  return out;
}

Mat2 fusedCovariance(const Mat2& U_prior, const Mat2& U_meas) {
  return (U_prior.inverse() + U_meas.inverse()).inverse();
}

const TargetEstimate& TargetMap::update(int id, const Vec2& z, const Mat2& U_meas) {
  TargetEstimate& est = estimates_[id];
  est = fuse(est, z, U_meas);
  return est;
}

const TargetEstimate* TargetMap::find(int id) const {
  const auto it = estimates_.find(id);
  return it == estimates_.end() ? nullptr : &it->second;
}

}  // namespace nbv
