#include "nbv/bundle/bundle_adjustment.hpp"

#include <ceres/ceres.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <set>
#include <sstream>

#include "nbv/sim/world.hpp"

namespace nbv {

namespace {

constexpr double kDegToRad = kPi / 180.0;
/// Corner signs (sigma: -1 left, +1 right; tau: +1 up, -1 down) of corners 0..3: top left, top
/// right, bottom right, bottom left.
constexpr double kSigma[4] = {-1, 1, 1, -1};
constexpr double kTau[4] = {1, 1, -1, -1};

/// The constants of the projection: the believed rig and the distortion's unit.
struct Camera {
  double f, b, cx, cy, distortion_unit;
};

Camera cameraOf(const StereoRig& rig) {
  return {rig.focal_px, rig.baseline_m, rig.cx, rig.cy, cornerDisplacementPx(rig, 1.0)};
}

/// The model of the header: corner j of a tag (pos: X, Y; shape: h, psi; a: half side) in eye
/// `eye_sign` (-1 left, +1 right) of the rig at `pose` (x, y, theta) corrected by c. False when
/// the corner is not in front of the eye.
template <typename T>
bool projectModel(const Camera& cam, const T* pose, const T* pos, const T* shape, const T* a,
                  const T* c, int j, double eye_sign, T* u, T* v) {
  using std::cos;
  using std::sin;
  const T f = cam.f * (1.0 + c[1]);
  const T b = cam.b * (1.0 + c[0]);
  const T cx = cam.cx + c[2], cy = cam.cy + c[3];
  const T sp = sin(shape[1]), cp = cos(shape[1]);
  const T Px = pos[0] + kSigma[j] * a[0] * (-sp);
  const T Py = pos[1] + kSigma[j] * a[0] * cp;
  const T height = shape[0] + kTau[j] * a[0];
  const T st = sin(pose[2]), ct = cos(pose[2]);
  const T dx = Px - pose[0], dy = Py - pose[1];
  // p_cam = R(theta)^T (P - r), R = [[sin, cos], [-cos, sin]].
  const T xc = st * dx - ct * dy;
  const T zc = ct * dx + st * dy;
  T X = xc - eye_sign * 0.5 * b, Y = height, Z = zc;
  if (eye_sign > 0) {
    const T w = c[4] / f, p = c[5] / f;  // yaw, then pitch, as the renderer turns the eye
    const T X1 = cos(w) * X + sin(w) * Z, Z1 = -sin(w) * X + cos(w) * Z;
    const T Y2 = cos(p) * Y - sin(p) * Z1, Z2 = sin(p) * Y + cos(p) * Z1;
    X = X1;
    Y = Y2;
    Z = Z2;
  }
  if (!(Z > T(1e-6))) return false;
  const T ur = f * X / Z + cx, vr = cy - f * Y / Z;
  const T k1 = c[6] / cam.distortion_unit;
  const T r2 = ((ur - cx) * (ur - cx) + (vr - cy) * (vr - cy)) / (f * f);
  // The detector's edge bias: every corner of the black square found c[7] px outside it.
  *u = cx + (ur - cx) * (1.0 - k1 * r2) + kSigma[j] * c[7];
  *v = cy + (vr - cy) * (1.0 - k1 * r2) - kTau[j] * c[7];
  return true;
}

/// Reprojection of the four corners of one tag in both eyes: 16 residuals (left corners 0..3 u,
/// v, then right), each (model - measured) / sigma.
struct CornerCost {
  Camera cam;
  TagCornerPixels left, right;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* pose, const T* pos, const T* shape, const T* a, const T* c,
                  T* res) const {
    for (int e = 0; e < 2; ++e) {
      const TagCornerPixels& m = e == 0 ? left : right;
      for (int j = 0; j < 4; ++j) {
        T u, v;
        if (!projectModel(cam, pose, pos, shape, a, c, j, e == 0 ? -1.0 : 1.0, &u, &v))
          return false;
        res[8 * e + 2 * j] = (u - m[j].x()) * inv_sigma;
        res[8 * e + 2 * j + 1] = (v - m[j].y()) * inv_sigma;
      }
    }
    return true;
  }
};

/// The odometry between consecutive keyframes i and j (see the header).
struct OdometryCost {
  Vec2 p_o;  ///< odom_i^-1 odom_j translation, i's body frame
  double dth_o, d, inv_sd_t, inv_sd_h;
  template <typename T>
  bool operator()(const T* pi, const T* pj, const T* drift, T* res) const {
    using std::atan2;
    using std::cos;
    using std::sin;
    const T st = sin(pi[2]), ct = cos(pi[2]);
    const T dx = pj[0] - pi[0], dy = pj[1] - pi[1];
    const T px = st * dx - ct * dy, pz = ct * dx + st * dy;
    res[0] = (px - (1.0 + drift[0]) * p_o.x()) * inv_sd_t;
    res[1] = (pz - (1.0 + drift[0]) * p_o.y()) * inv_sd_t;
    const T a = pj[2] - pi[2] - dth_o - d * drift[1];
    res[2] = atan2(sin(a), cos(a)) * inv_sd_h;
    return true;
  }
};

/// A diagonal Gaussian prior x_i / sd_i on a block of N.
template <int N>
struct PriorCost {
  std::array<double, N> inv_sd;
  template <typename T>
  bool operator()(const T* x, T* res) const {
    for (int i = 0; i < N; ++i) res[i] = x[i] * inv_sd[i];
    return true;
  }
};

/// The believed rig's triangulation of one corner pair: camera-frame (x, z) and height y.
bool triangulateCorner(const StereoRig& rig, const Vec2& l, const Vec2& r, Eigen::Vector3d* p) {
  const double xl = l.x() - rig.cx, xr = r.x() - rig.cx, d = xl - xr;
  if (!(d > 1e-6)) return false;
  const double z = rig.baseline_m * rig.focal_px / d;
  const double x = rig.baseline_m * (xl + xr) / (2.0 * d);
  const double y = (rig.cy - 0.5 * (l.y() + r.y())) * z / rig.focal_px;
  *p = Eigen::Vector3d(x, y, z);
  return true;
}

/// One tag's geometry in the rig frame from one frame: centre (x, z), height, the viewer's right
/// rho (unit, rig frame), the two vertical edges' centres (x, z) and the half side.
struct TagInRig {
  Vec2 centre, left_edge, right_edge, rho;
  double height = 0, half_side = 0;
};

bool tagInRig(const StereoRig& rig, const BundleTagObservation& o, TagInRig* t) {
  Eigen::Vector3d p[4];
  for (int j = 0; j < 4; ++j)
    if (!triangulateCorner(rig, o.left[j], o.right[j], &p[j])) return false;
  auto xz = [](const Eigen::Vector3d& q) { return Vec2(q.x(), q.z()); };
  t->left_edge = 0.5 * (xz(p[0]) + xz(p[3]));
  t->right_edge = 0.5 * (xz(p[1]) + xz(p[2]));
  t->centre = 0.5 * (t->left_edge + t->right_edge);
  const Vec2 span = t->right_edge - t->left_edge;
  if (!(span.norm() > 1e-9)) return false;
  t->rho = span / span.norm();
  t->height = 0.25 * (p[0].y() + p[1].y() + p[2].y() + p[3].y());
  t->half_side = 0.25 * (span.norm() + 0.5 * (p[0].y() - p[3].y() + p[1].y() - p[2].y()));
  return true;
}

/// The rigid motion (rotation angle phi, translation t) with X = Rot(phi) p + t that best maps
/// the points p onto X (2-D Kabsch).
void kabsch2(const std::vector<Vec2>& p, const std::vector<Vec2>& X, double* phi, Vec2* t) {
  Vec2 pm = Vec2::Zero(), Xm = Vec2::Zero();
  for (std::size_t i = 0; i < p.size(); ++i) pm += p[i], Xm += X[i];
  pm /= static_cast<double>(p.size());
  Xm /= static_cast<double>(p.size());
  double sxx = 0, sxy = 0;  // sum of dot and cross products of the centred points
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2 a = p[i] - pm, b = X[i] - Xm;
    sxx += a.dot(b);
    sxy += a.x() * b.y() - a.y() * b.x();
  }
  *phi = std::atan2(sxy, sxx);
  const double c = std::cos(*phi), s = std::sin(*phi);
  Mat2 R;
  R << c, -s, s, c;
  *t = Xm - R * pm;
}

/// Parameter blocks of the problem, kept at stable addresses.
struct TagBlock {
  std::array<double, 2> pos{};
  std::array<double, 2> shape{};  // height, yaw
  double half = 0;                // its own half side when known
  bool yaw_known = false, height_known = false;
  int observations = 0;
};

class Progress : public ceres::IterationCallback {
 public:
  explicit Progress(const std::function<void(const BundleProgress&)>& fn) : fn_(fn) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    if (fn_) fn_({"solve", s.iteration, s.cost});
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<void(const BundleProgress&)>& fn_;
};

double sdOr(double sd, double held) {
  return sd > 0 ? sd : held;
}

}  // namespace

std::array<const char*, 8> RigCorrection::names() {
  return {"baseline_rel", "focal_rel",      "cx_px",         "cy_px",
          "right_yaw_px", "right_pitch_px", "distortion_px", "edge_bias_px"};
}

StereoRig RigCorrection::apply(const StereoRig& rig) const {
  StereoRig out = rig;
  out.baseline_m *= 1.0 + baseline_rel;
  out.focal_px *= 1.0 + focal_rel;
  out.cx += cx_px;
  out.cy += cy_px;
  return out;
}

bool BundleOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  const CalibrationUncertainty& c = calibration;
  const BundleOdometryPrior& o = odometry;
  const double sds[] = {c.baseline_rel,
                        c.focal_rel,
                        c.principal_point_px,
                        c.horizontal_misalignment_px,
                        c.vertical_misalignment_px,
                        c.residual_distortion_px,
                        o.translation_rel_sd,
                        o.heading_sd_deg_per_m,
                        o.turn_rel_sd,
                        o.scale_drift_sd,
                        o.heading_drift_sd_deg_per_m};
  std::string rig_why;
  if (!rig.isValid(&rig_why))
    msg << "the rig: " << rig_why;
  else if (!(corner_sigma_px > 0.0 && std::isfinite(corner_sigma_px)))
    msg << "the corner noise must be a positive number of pixels, got " << corner_sigma_px;
  else if (!(keyframe_px >= 0.0 && std::isfinite(keyframe_px)))
    msg << "the keyframe spacing must be >= 0 px, got " << keyframe_px;
  else if (!(huber >= 0.0 && std::isfinite(huber)))
    msg << "the Huber threshold must be >= 0 sigmas, got " << huber;
  else if (max_iterations < 1)
    msg << "the iterations must be >= 1, got " << max_iterations;
  else if (threads < 1)
    msg << "the threads must be >= 1, got " << threads;
  else if (!(edge_bias_sd_px >= 0.0 && std::isfinite(edge_bias_sd_px)))
    msg << "the edge bias deviation must be >= 0 px, got " << edge_bias_sd_px;
  else if (!(o.floor_m > 0.0 && o.floor_rad > 0.0))
    msg << "the odometry's floors must be positive";
  else if (!std::all_of(std::begin(sds), std::end(sds),
                        [](double s) { return std::isfinite(s) && s >= 0.0; }))
    msg << "every standard deviation of the calibration and the odometry must be finite and >= 0";
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

TagCornerPixels orderCorners(const TagCornerPixels& in) {
  std::array<int, 4> idx{0, 1, 2, 3};
  std::sort(idx.begin(), idx.end(), [&](int a, int b) { return in[a].y() < in[b].y(); });
  TagCornerPixels out;
  const bool top_swap = in[idx[0]].x() > in[idx[1]].x();
  out[0] = in[idx[top_swap ? 1 : 0]];
  out[1] = in[idx[top_swap ? 0 : 1]];
  const bool bottom_swap = in[idx[2]].x() < in[idx[3]].x();  // corner 2 is bottom right
  out[2] = in[idx[bottom_swap ? 3 : 2]];
  out[3] = in[idx[bottom_swap ? 2 : 3]];
  return out;
}

bool projectTagCorner(const StereoRig& rig, const RigCorrection& corr, const Pose2& pose,
                      const Vec2& centre, double height_m, double yaw, double half_side_m,
                      int corner, Eye eye, Vec2* uv) {
  const Camera cam = cameraOf(rig);
  const double p[3] = {pose.r.x(), pose.r.y(), pose.theta};
  const double pos[2] = {centre.x(), centre.y()};
  const double shape[2] = {height_m, yaw};
  const std::array<double, 8> c = corr.values();
  double u = 0, v = 0;
  if (!projectModel(cam, p, pos, shape, &half_side_m, c.data(), corner, baselineSign(eye), &u, &v))
    return false;
  *uv = Vec2(u, v);
  return true;
}

bool bundleAdjust(const std::vector<BundleFrame>& frames, const BundleOptions& opt,
                  BundleResult* result, const std::function<void(const BundleProgress&)>& progress,
                  std::string* why) {
  using Clock = std::chrono::steady_clock;
  std::string local_why;
  if (!why) why = &local_why;
  if (!opt.isValid(why)) return false;
  const StereoRig& rig = opt.rig;
  const Camera cam = cameraOf(rig);
  if (progress) progress({"initialize", 0, 0});

  // Keyframes: ordered corners; the first frame that sees a tag, then every frame whose view is
  // new: a tag never seen before, or at least keyframe_px from the view of every keyframe kept
  // so far (the largest motion of a tag both see, left-eye corner mean). A path that comes back
  // near a view it had (the next-best-view's dithering) adds no keyframe: the detector's error
  // depends on where a tag falls on the pixel grid, so a repeated view repeats its error.
  struct Key {
    const BundleFrame* frame;
    std::vector<BundleTagObservation> tags;     // corners ordered
    std::vector<std::pair<int, Vec2>> centres;  // (id, left-eye corner mean), by id
  };
  std::vector<Key> keys;
  std::set<int> seen_tags;
  // The largest motion of a tag seen by both views (infinite when they share none).
  const auto motion = [](const std::vector<std::pair<int, Vec2>>& a,
                         const std::vector<std::pair<int, Vec2>>& b) {
    double d = -1.0;
    for (std::size_t i = 0, j = 0; i < a.size() && j < b.size();) {
      if (a[i].first < b[j].first) {
        ++i;
      } else if (b[j].first < a[i].first) {
        ++j;
      } else {
        d = std::max(d, (a[i++].second - b[j++].second).norm());
      }
    }
    return d < 0.0 ? std::numeric_limits<double>::infinity() : d;
  };
  for (const BundleFrame& f : frames) {
    if (f.tags.empty()) continue;
    Key k{&f, {}, {}};
    bool key = keys.empty();
    for (const BundleTagObservation& o : f.tags) {
      BundleTagObservation ord{o.id, orderCorners(o.left), orderCorners(o.right)};
      bool finite = true;
      for (int j = 0; j < 4; ++j)
        finite = finite && ord.left[j].allFinite() && ord.right[j].allFinite();
      if (!finite) continue;
      k.centres.emplace_back(o.id, 0.25 * (ord.left[0] + ord.left[1] + ord.left[2] + ord.left[3]));
      if (!seen_tags.count(o.id)) key = true;
      k.tags.push_back(ord);
    }
    if (k.tags.empty()) continue;
    std::sort(k.centres.begin(), k.centres.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    if (!key) {
      key = true;
      for (const Key& kept : keys)
        if (motion(k.centres, kept.centres) < opt.keyframe_px) {
          key = false;
          break;
        }
    }
    if (!key) continue;
    for (const BundleTagObservation& o : k.tags) seen_tags.insert(o.id);
    keys.push_back(std::move(k));
  }
  if (keys.empty()) {
    *why = "no frame sees a tag in both eyes: nothing to estimate";
    return false;
  }
  bool odometry = true;
  for (const Key& k : keys) odometry = odometry && k.frame->odometry.has_value();

  // Initial values: poses from the odometry or, without it, each keyframe aligned onto the tags
  // mapped so far; tags triangulated at their first keyframe.
  std::vector<std::array<double, 3>> poses(keys.size());
  std::map<int, TagBlock> tags;
  double shared_half = 0;
  int shared_half_n = 0;
  bool any_unknown_size = false;
  auto priorOf = [&](int id) {
    const auto it = opt.tags.find(id);
    return it == opt.tags.end() ? opt.default_tag : it->second;
  };
  Pose2 prev = odometry ? *keys.front().frame->odometry : opt.start;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    Pose2 pose = prev;
    std::vector<TagInRig> seen(keys[k].tags.size());
    std::vector<bool> ok(keys[k].tags.size());
    for (std::size_t i = 0; i < keys[k].tags.size(); ++i)
      ok[i] = tagInRig(rig, keys[k].tags[i], &seen[i]);
    if (odometry) {
      pose = *keys[k].frame->odometry;
    } else if (k > 0) {
      std::vector<Vec2> p, X;
      for (std::size_t i = 0; i < seen.size(); ++i) {
        const auto it = tags.find(keys[k].tags[i].id);
        if (!ok[i] || it == tags.end()) continue;
        const TagBlock& t = it->second;
        const Vec2 c(t.pos[0], t.pos[1]);
        const Vec2 rho(-std::sin(t.shape[1]), std::cos(t.shape[1]));
        const double a = t.half > 0 ? t.half : seen[i].half_side;
        p.push_back(seen[i].left_edge);
        X.push_back(c - a * rho);
        p.push_back(seen[i].right_edge);
        X.push_back(c + a * rho);
      }
      if (p.size() >= 2) {
        double phi = 0;
        Vec2 t;
        kabsch2(p, X, &phi, &t);
        pose.r = t;
        // Rot(phi) = R(theta) = Rot(theta - pi/2); theta kept continuous with the previous one.
        pose.theta = prev.theta + wrapAngle(phi + 0.5 * kPi - prev.theta);
      }
    }
    poses[k] = {pose.r.x(), pose.r.y(), pose.theta};
    prev = pose;
    for (std::size_t i = 0; i < seen.size(); ++i) {
      const int id = keys[k].tags[i].id;
      auto it = tags.find(id);
      if (it != tags.end()) {
        ++it->second.observations;
        continue;
      }
      if (!ok[i]) continue;
      const BundleTagPrior pr = priorOf(id);
      TagBlock t;
      const Vec2 c = pose.toGlobal(seen[i].centre);
      const Vec2 rho = pose.R_CtoG() * seen[i].rho;
      t.pos = {c.x(), c.y()};
      t.shape = {pr.height_m ? *pr.height_m : seen[i].height,
                 pr.yaw ? *pr.yaw : std::atan2(-rho.x(), rho.y())};
      t.yaw_known = pr.yaw.has_value();
      t.height_known = pr.height_m.has_value();
      t.half = pr.half_side_m;
      t.observations = 1;
      if (!(t.half > 0)) {
        any_unknown_size = true;
        shared_half += seen[i].half_side;
        ++shared_half_n;
      }
      tags.emplace(id, t);
    }
  }
  if (shared_half_n > 0) shared_half /= shared_half_n;

  ceres::Problem problem;
  std::array<double, 8> corr{};
  std::array<double, 2> drift{};
  // One loss shared by every reprojection block (the problem owns it and deletes it once).
  ceres::LossFunction* loss = opt.huber > 0 ? new ceres::HuberLoss(opt.huber) : nullptr;
  int corner_blocks = 0;
  for (std::size_t k = 0; k < keys.size(); ++k) {
    for (const BundleTagObservation& o : keys[k].tags) {
      auto it = tags.find(o.id);
      if (it == tags.end()) continue;
      TagBlock& t = it->second;
      double* half = t.half > 0 ? &t.half : &shared_half;
      auto* cost = new ceres::AutoDiffCostFunction<CornerCost, 16, 3, 2, 2, 1, 8>(
          new CornerCost{cam, o.left, o.right, 1.0 / opt.corner_sigma_px});
      problem.AddResidualBlock(cost, loss, poses[k].data(), t.pos.data(), t.shape.data(), half,
                               corr.data());
      ++corner_blocks;
    }
  }
  if (corner_blocks == 0) {
    delete loss;
    *why = "no tag could be triangulated (every disparity <= 0): nothing to estimate";
    return false;
  }
  for (auto& [id, t] : tags) {
    (void)id;
    if (t.yaw_known && t.height_known)
      problem.SetParameterBlockConstant(t.shape.data());
    else if (t.yaw_known || t.height_known)
      problem.SetManifold(t.shape.data(), new ceres::SubsetManifold(2, {t.yaw_known ? 1 : 0}));
    if (t.half > 0) problem.SetParameterBlockConstant(&t.half);
  }
  problem.SetParameterBlockConstant(poses.front().data());
  {
    const CalibrationUncertainty& c = opt.calibration;
    const double held = 1e-9;
    auto* prior = new ceres::AutoDiffCostFunction<PriorCost<8>, 8, 8>(new PriorCost<8>{
        {1.0 / sdOr(c.baseline_rel, held), 1.0 / sdOr(c.focal_rel, held),
         1.0 / sdOr(c.principal_point_px, held), 1.0 / sdOr(c.principal_point_px, held),
         1.0 / sdOr(c.horizontal_misalignment_px, held),
         1.0 / sdOr(c.vertical_misalignment_px, held), 1.0 / sdOr(c.residual_distortion_px, held),
         1.0 / sdOr(opt.edge_bias_sd_px, held)}});
    problem.AddResidualBlock(prior, nullptr, corr.data());
  }
  const BundleOdometryPrior& ou = opt.odometry;
  if (odometry && keys.size() > 1) {
    for (std::size_t k = 1; k < keys.size(); ++k) {
      const Pose2& oi = *keys[k - 1].frame->odometry;
      const Pose2& oj = *keys[k].frame->odometry;
      const Vec2 p_o = oi.toCamera(oj.r);
      const double dth = wrapAngle(oj.theta - oi.theta), d = p_o.norm();
      const double sd_t = std::max(ou.translation_rel_sd * d, ou.floor_m);
      const double sd_h = std::max(
          std::hypot(ou.heading_sd_deg_per_m * kDegToRad * d, ou.turn_rel_sd * dth), ou.floor_rad);
      auto* cost = new ceres::AutoDiffCostFunction<OdometryCost, 3, 3, 3, 2>(
          new OdometryCost{p_o, dth, d, 1.0 / sd_t, 1.0 / sd_h});
      problem.AddResidualBlock(cost, nullptr, poses[k - 1].data(), poses[k].data(), drift.data());
    }
    auto* prior = new ceres::AutoDiffCostFunction<PriorCost<2>, 2, 2>(
        new PriorCost<2>{{1.0 / sdOr(ou.scale_drift_sd, 1e-9),
                          1.0 / sdOr(ou.heading_drift_sd_deg_per_m * kDegToRad, 1e-9)}});
    problem.AddResidualBlock(prior, nullptr, drift.data());
  }

  auto reprojectionSquares = [&](double* sum) {
    // Sum of squared normalized reprojection residuals (no loss), over every corner block.
    double s = 0;
    std::vector<double> res(16);
    for (std::size_t k = 0; k < keys.size(); ++k)
      for (const BundleTagObservation& o : keys[k].tags) {
        auto it = tags.find(o.id);
        if (it == tags.end()) continue;
        TagBlock& t = it->second;
        const double* half = t.half > 0 ? &t.half : &shared_half;
        CornerCost cc{cam, o.left, o.right, 1.0 / opt.corner_sigma_px};
        if (!cc(poses[k].data(), t.pos.data(), t.shape.data(), half, corr.data(), res.data()))
          continue;
        for (double r : res) s += r * r;
      }
    *sum = s;
  };
  const int n_res = 16 * corner_blocks;
  double sq0 = 0;
  reprojectionSquares(&sq0);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = opt.max_iterations;
  so.num_threads = opt.threads;
  so.logging_type = ceres::SILENT;
  so.minimizer_progress_to_stdout = false;
  Progress cb(progress);
  so.callbacks.push_back(&cb);
  ceres::Solver::Summary summary;
  const auto t0 = Clock::now();
  ceres::Solve(so, &problem, &summary);
  const double solve_s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (!summary.IsSolutionUsable()) {
    *why = "the bundle adjustment failed: " + summary.message;
    return false;
  }
  double sq = 0;
  reprojectionSquares(&sq);

  // Marginal covariances.
  if (progress)
    progress({"covariance", summary.iterations.empty() ? 0 : summary.iterations.back().iteration,
              summary.final_cost});
  const auto t1 = Clock::now();
  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::SPARSE_QR;
  copt.num_threads = opt.threads;
  ceres::Covariance covariance(copt);
  std::vector<std::pair<const double*, const double*>> blocks;
  for (auto& [id, t] : tags) {
    (void)id;
    blocks.emplace_back(t.pos.data(), t.pos.data());
    if (!(t.yaw_known && t.height_known)) blocks.emplace_back(t.shape.data(), t.shape.data());
  }
  blocks.emplace_back(corr.data(), corr.data());
  if (odometry && keys.size() > 1) blocks.emplace_back(drift.data(), drift.data());
  if (any_unknown_size) blocks.emplace_back(&shared_half, &shared_half);
  for (std::size_t k = 1; k < keys.size(); ++k)
    blocks.emplace_back(poses[k].data(), poses[k].data());
  if (!covariance.Compute(blocks, &problem)) {
    *why =
        "the bundle adjustment's covariance could not be computed (a rank-deficient problem: "
        "too few views of the tags)";
    return false;
  }
  const double cov_s = std::chrono::duration<double>(Clock::now() - t1).count();

  BundleResult out;
  out.frames = static_cast<int>(frames.size());
  out.keyframes = static_cast<int>(keys.size());
  out.corner_residuals = n_res;
  out.iterations = static_cast<int>(summary.iterations.size());
  out.converged = summary.termination_type == ceres::CONVERGENCE;
  out.termination = summary.message;
  out.solve_s = solve_s;
  out.covariance_s = cov_s;
  out.initial_rms_px = n_res > 0 ? opt.corner_sigma_px * std::sqrt(sq0 / n_res) : 0;
  out.final_rms_px = n_res > 0 ? opt.corner_sigma_px * std::sqrt(sq / n_res) : 0;
  const int n_par = summary.num_effective_parameters;
  const int dof = std::max(1, n_res - n_par);
  out.variance_factor = sq / dof;
  out.covariance_scale = opt.scale_by_variance_factor ? std::max(1.0, out.variance_factor) : 1.0;
  const double s2 = out.covariance_scale;

  for (auto& [id, t] : tags) {
    BundleTag bt;
    bt.id = id;
    bt.position = Vec2(t.pos[0], t.pos[1]);
    double c2[4];
    covariance.GetCovarianceBlock(t.pos.data(), t.pos.data(), c2);
    bt.covariance << c2[0], c2[1], c2[2], c2[3];
    bt.covariance *= s2;
    bt.height_m = t.shape[0];
    bt.yaw = wrapAngle(t.shape[1]);
    bt.yaw_estimated = !t.yaw_known;
    bt.height_estimated = !t.height_known;
    bt.half_side_m = t.half > 0 ? t.half : shared_half;
    bt.observations = t.observations;
    out.tags.push_back(bt);
  }
  out.rig.baseline_rel = corr[0];
  out.rig.focal_rel = corr[1];
  out.rig.cx_px = corr[2];
  out.rig.cy_px = corr[3];
  out.rig.right_yaw_px = corr[4];
  out.rig.right_pitch_px = corr[5];
  out.rig.distortion_px = corr[6];
  out.rig.edge_bias_px = corr[7];
  {
    Eigen::Matrix<double, 8, 8, Eigen::RowMajor> c;
    covariance.GetCovarianceBlock(corr.data(), corr.data(), c.data());
    out.rig.covariance = s2 * c;
  }
  out.odometry_used = odometry && keys.size() > 1;
  if (out.odometry_used) {
    out.scale_drift = drift[0];
    out.heading_drift_rad_per_m = drift[1];
    double c2[4];
    covariance.GetCovarianceBlock(drift.data(), drift.data(), c2);
    out.drift_covariance << c2[0], c2[1], c2[2], c2[3];
    out.drift_covariance *= s2;
  }
  out.half_side_estimated = any_unknown_size;
  if (any_unknown_size) {
    double c1 = 0;
    covariance.GetCovarianceBlock(&shared_half, &shared_half, &c1);
    out.half_side_m = shared_half;
    out.half_side_sd_m = std::sqrt(std::max(0.0, s2 * c1));
  }
  for (std::size_t k = 0; k < keys.size(); ++k) {
    BundlePose bp;
    bp.frame = keys[k].frame->frame;
    bp.pose.r = Vec2(poses[k][0], poses[k][1]);
    bp.pose.theta = wrapAngle(poses[k][2]);
    bp.held = k == 0;
    if (k > 0) {
      Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c;
      covariance.GetCovarianceBlock(poses[k].data(), poses[k].data(), c.data());
      bp.covariance = s2 * c;
    }
    bp.odometry = keys[k].frame->odometry;
    bp.truth = keys[k].frame->truth;
    out.trajectory.push_back(bp);
  }
  *result = std::move(out);
  return true;
}

}  // namespace nbv
