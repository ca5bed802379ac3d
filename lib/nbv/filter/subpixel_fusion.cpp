#include "nbv/filter/subpixel_fusion.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cassert>
#include <cmath>
#include <sstream>

namespace nbv {

std::optional<Vec2> projectGlobal(const StereoRig& rig, const Pose2& rig_pose, const Vec2& x_G,
                                  Mat2* J_u_x) {
  const Mat2 R = rig_pose.R_CtoG();
  const Vec2 p = R.transpose() * (x_G - rig_pose.r);
  if (!(p.y() > 0.0)) return std::nullopt;
  const double f = rig.focal_px, hb = 0.5 * rig.baseline_m, z = p.y();
  const Vec2 u(f * (p.x() + hb) / z + rig.cx, f * (p.x() - hb) / z + rig.cx);
  if (J_u_x) {
    // (S1): d(u_L, u_R)/dp, then dp/dx = R^T.
    Mat2 J_u_p;
    J_u_p << f / z, -f * (p.x() + hb) / (z * z), f / z, -f * (p.x() - hb) / (z * z);
    *J_u_x = J_u_p * R.transpose();
  }
  return u;
}

std::optional<double> imageChangePx(const StereoRig& rig, const Pose2& a, const Pose2& b,
                                    const Vec2& x_G, double half_size_m) {
  const auto ua = projectGlobal(rig, a, x_G), ub = projectGlobal(rig, b, x_G);
  if (!ua || !ub) return std::nullopt;
  const double za = a.toCamera(x_G).y(), zb = b.toCamera(x_G).y();
  // (N6)
  return 0.5 * (*ub - *ua).cwiseAbs().sum() +
         half_size_m * rig.focal_px * std::abs(zb - za) / (zb * zb);
}

bool SubpixelOptions::isValid(std::string* why) const {
  if (max_iterations < 1) {
    if (why) *why = "max_iterations must be >= 1, got " + std::to_string(max_iterations);
    return false;
  }
  if (!(convergence_m >= 0.0) || !std::isfinite(convergence_m)) {
    if (why) *why = "convergence_m must be finite and >= 0";
    return false;
  }
  return true;
}

SubpixelFusion::SubpixelFusion(const StereoRig& rig, const DetectorNoise& noise,
                               const SubpixelOptions& options)
    : rig_(rig), noise_(noise), opt_(options) {
  assert(rig.isValid() && "SubpixelFusion: invalid rig");
  assert(noise.isValid() && "SubpixelFusion: invalid detector noise");
  assert(options.isValid(nullptr) && "SubpixelFusion: invalid options");
}

namespace {
void setWhy(std::string* why, const std::string& m) {
  if (why) *why = m;
}
}  // namespace

bool SubpixelFusion::initialize(Track* t, const Pose2& pose, const Vec2& z,
                                std::string* why) const {
  Mat2 J_p_x;
  auto p = triangulate(rig_, z.x() - rig_.cx, z.y() - rig_.cx, &J_p_x, why);
  if (!p) return false;
  const Mat2 A = pose.R_CtoG() * J_p_x;  // dx_G / d(u_L, u_R)
  const double sb2 = noise_.sigma_bias_px * noise_.sigma_bias_px;
  const Vec2 sc2(noise_.left.sigma_ar_px * noise_.left.sigma_ar_px,
                 noise_.right.sigma_ar_px * noise_.right.sigma_ar_px);
  const Vec2 sw2(noise_.left.sigma_white_px * noise_.left.sigma_white_px,
                 noise_.right.sigma_white_px * noise_.right.sigma_white_px);
  // (S3)
  t->s.setZero();
  t->s.head<2>() = pose.toGlobal(*p);
  t->P.setZero();
  const Mat2 N = sb2 * Mat2::Ones() + Mat2((sc2 + sw2).asDiagonal());
  t->P.topLeftCorner<2, 2>() = A * N * A.transpose();
  t->P.block<2, 1>(0, 2) = -A * Vec2::Ones() * sb2;
  t->P.block<2, 2>(0, 3) = -A * Mat2(sc2.asDiagonal());
  t->P(2, 2) = sb2;
  t->P.block<2, 2>(3, 3) = sc2.asDiagonal();
  t->P.block<3, 2>(2, 0) = t->P.block<2, 3>(0, 2).transpose();
  t->S.setZero();
  return true;
}

void SubpixelFusion::predict(Track* t, double steps) const {
  // F and Qd of the header: state i decays by phi^g and gains s^2 (1 - phi^(2 g)).
  const double phi[3] = {noise_.phi_bias, noise_.left.phi, noise_.right.phi};
  const double sd[3] = {noise_.sigma_bias_px, noise_.left.sigma_ar_px, noise_.right.sigma_ar_px};
  for (int j = 0; j < 3; ++j) {
    const double a = std::pow(phi[j], steps);
    const int i = 2 + j;
    t->s(i) *= a;
    t->P.row(i) *= a;
    t->P.col(i) *= a;
    t->P(i, i) += sd[j] * sd[j] * (1.0 - a * a);
    if (shared_) t->S.row(i) *= a;  // S <- F S
  }
}

Mat2 SubpixelFusion::whiteCovariance() const {
  return Vec2(noise_.left.sigma_white_px * noise_.left.sigma_white_px,
              noise_.right.sigma_white_px * noise_.right.sigma_white_px)
      .asDiagonal();
}

bool SubpixelFusion::linearize(const State& s, const Pose2& pose, Eigen::Matrix<double, 2, 5>* H,
                               Vec2* h) const {
  Mat2 J;
  auto u = projectGlobal(rig_, pose, s.head<2>(), &J);
  if (!u) return false;
  // (S1)
  H->setZero();
  H->block<2, 2>(0, 0) = J;
  H->col(2).setOnes();
  H->block<2, 2>(0, 3).setIdentity();
  if (h) *h = *u + Vec2::Constant(s(2)) + s.segment<2>(3);
  return true;
}

Eigen::Matrix<double, 5, 2> SubpixelFusion::gain(const Cov& P,
                                                 const Eigen::Matrix<double, 2, 5>& H) const {
  const Mat2 S = H * P * H.transpose() + whiteCovariance();
  Eigen::Matrix<double, 5, 2> K = P * H.transpose() * S.inverse();
  if (opt_.bias == BiasHandling::Consider) K.row(2).setZero();
  return K;
}

SubpixelFusion::Cov SubpixelFusion::joseph(const Cov& P, const Eigen::Matrix<double, 2, 5>& H,
                                           const Eigen::Matrix<double, 5, 2>& K) const {
  const Cov IKH = Cov::Identity() - K * H;
  const Cov Pn = IKH * P * IKH.transpose() + K * whiteCovariance() * K.transpose();
  return 0.5 * (Pn + Pn.transpose());
}

bool SubpixelFusion::correct(Track* t, const Pose2& pose, const Vec2& z, std::string* why,
                             const SharedJacobian* H_c) const {
  using Mat25 = Eigen::Matrix<double, 2, 5>;
  using Mat52 = Eigen::Matrix<double, 5, 2>;
  const State s_prior = t->s;
  const Cov& P = t->P;
  State s = s_prior;
  Mat25 H = Mat25::Zero();
  Mat52 K = Mat52::Zero();
  for (int it = 0; it < opt_.max_iterations; ++it) {
    Vec2 h;
    if (!linearize(s, pose, &H, &h)) {
      setWhy(why, "the target's estimate is behind the rig");
      return false;
    }
    K = gain(P, H);
    // (S2)
    const State next = s_prior + K * (z - h - H * (s_prior - s));
    const double step = (next.head<2>() - s.head<2>()).norm();
    s = next;
    if (step < opt_.convergence_m) break;
  }
  if (!s.allFinite()) {
    setWhy(why, "the update diverged (non-finite state)");
    return false;
  }
  // Joseph form with the last linearization.
  t->s = s;
  t->P = joseph(P, H, K);
  if (H_c) t->S = (Cov::Identity() - K * H) * t->S + K * *H_c;  // (S5)
  return true;
}

std::optional<Mat2> SubpixelFusion::predictCovariance(int id, const Pose2& pose,
                                                      const SharedJacobian* H_c) const {
  const auto it = tracks_.find(id);
  if (it == tracks_.end()) return std::nullopt;
  Track t = it->second;
  const auto change =
      imageChangePx(rig_, t.last_pose, pose, t.s.head<2>(), noise_.clock_half_size_m);
  if (!change) return std::nullopt;
  predict(&t, noise_.steps(*change, 1));
  Eigen::Matrix<double, 2, 5> H;
  if (!linearize(t.s, pose, &H, nullptr)) return std::nullopt;
  // (S4)
  const Eigen::Matrix<double, 5, 2> K = gain(t.P, H);
  const Mat2 P = joseph(t.P, H, K).topLeftCorner<2, 2>();
  if (!shared_ || !H_c) return P;
  // (S5) at the candidate.
  const Eigen::Matrix<double, 2, kSharedParams> Sx =
      ((Cov::Identity() - K * H) * t.S + K * *H_c).topRows<2>();
  const Mat2 U = P + sharedCovariance(Sx, shared_var_);
  return Mat2(0.5 * (U + U.transpose()));
}

const TargetEstimate* SubpixelFusion::update(int id, int frame, const Pose2& pose, double u_left,
                                             double u_right, std::string* why,
                                             const SharedJacobian* H_c) {
  if (!shared_) H_c = nullptr;
  if (!std::isfinite(u_left) || !std::isfinite(u_right) || !pose.r.allFinite() ||
      !std::isfinite(pose.theta)) {
    setWhy(why, "target " + std::to_string(id) + ": observation not finite");
    return nullptr;
  }
  const Vec2 z(u_left - noise_.left.mean_px, u_right - noise_.right.mean_px);
  auto it = tracks_.find(id);
  if (it == tracks_.end()) {
    Track t;
    if (!initialize(&t, pose, z, why)) return nullptr;
    if (H_c) {
      Mat2 J_p_x;
      triangulate(rig_, z.x() - rig_.cx, z.y() - rig_.cx, &J_p_x);
      t.S.topRows<2>() = pose.R_CtoG() * J_p_x * *H_c;  // (S5) at (S3)
    }
    t.last_frame = frame;
    t.last_pose = pose;
    it = tracks_.emplace(id, t).first;
  } else {
    Track t = it->second;
    if (frame <= t.last_frame) {
      std::ostringstream msg;
      msg << "target " << id << ": frame " << frame << " not after its previous observation "
          << t.last_frame;
      setWhy(why, msg.str());
      return nullptr;
    }
    const int frames = frame - t.last_frame;
    const auto change =
        imageChangePx(rig_, t.last_pose, pose, t.s.head<2>(), noise_.clock_half_size_m);
    // A target behind either pose has no image to compare: count the frames.
    predict(&t, change ? noise_.steps(*change, frames) : static_cast<double>(frames));
    if (!correct(&t, pose, z, why, H_c)) return nullptr;
    t.last_frame = frame;
    t.last_pose = pose;
    it->second = t;
  }
  TargetEstimate& e = estimates_[id];
  e.mean = it->second.s.head<2>();
  e.cov = it->second.P.topLeftCorner<2, 2>();
  if (shared_) {
    const Mat2 C = sharedCovariance(it->second.S.topRows<2>(), shared_var_);
    e.cov_shared = 0.5 * (C + C.transpose());
    e.cov += e.cov_shared;
  }
  ++e.updates;
  return &e;
}

const TargetEstimate* SubpixelFusion::update(int id, const Pose2& pose, double u_left,
                                             double u_right, std::string* why,
                                             const SharedJacobian* H_c) {
  auto it = tracks_.find(id);
  const int frame = it == tracks_.end() ? 0 : it->second.last_frame + 1;
  return update(id, frame, pose, u_left, u_right, why, H_c);
}

const TargetEstimate* SubpixelFusion::find(int id) const {
  auto it = estimates_.find(id);
  return it == estimates_.end() ? nullptr : &it->second;
}

const SubpixelFusion::State* SubpixelFusion::state(int id) const {
  auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : &it->second.s;
}

const SubpixelFusion::Cov* SubpixelFusion::stateCovariance(int id) const {
  auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : &it->second.P;
}

std::optional<Mat2> SubpixelFusionMap::predictCovariance(int id, const Pose2& pose) const {
  if (!shared_) return fusion_.predictCovariance(id, pose);
  const TargetEstimate* e = fusion_.find(id);
  SharedJacobian H;
  if (!e || !candidateSensitivity(pose, pose.R_CtoG(), e->mean, &H)) return std::nullopt;
  return fusion_.predictCovariance(id, pose, &H);
}

const TargetEstimate& SubpixelFusionMap::update(int id, const Observation& obs) {
  std::string why;
  if (shared_ && !considering_) {
    fusion_.considerShared(shared_var_);
    considering_ = true;
  }
  const SharedJacobian* H = shared_ && obs.shared ? &obs.H_shared : nullptr;
  const TargetEstimate* e =
      obs.frame < 0 ? fusion_.update(id, obs.pose, obs.m.u_left, obs.m.u_right, &why, H)
                    : fusion_.update(id, obs.frame, obs.pose, obs.m.u_left, obs.m.u_right, &why, H);
  if (!e) {
    ++rejected_;
    last_rejection_ = why;
    static const TargetEstimate kUnseen{};
    const auto it = estimates_.find(id);
    return it == estimates_.end() ? kUnseen : it->second;
  }
  return estimates_[id] = *e;
}

}  // namespace nbv
