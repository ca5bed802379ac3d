#include "nbv/bundle/bundle_report.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"

namespace nbv {

namespace {

constexpr double kChi2_2dof_95 = 5.991464547107979;

Mat2 rot(double a) {
  Mat2 R;
  R << std::cos(a), -std::sin(a), std::sin(a), std::cos(a);
  return R;
}

double sdOf(double variance) {
  return std::sqrt(std::max(0.0, variance));
}

}  // namespace

BundleEvaluation evaluateBundle(const BundleResult& r, const std::map<int, Vec2>& truth,
                                bool align) {
  BundleEvaluation e;
  std::vector<std::pair<const BundleTag*, Vec2>> pairs;
  for (const BundleTag& t : r.tags) {
    const auto it = truth.find(t.id);
    if (it != truth.end()) pairs.emplace_back(&t, it->second);
  }
  e.tags_with_truth = static_cast<int>(pairs.size());
  Mat2 R = Mat2::Identity();
  Vec2 tr = Vec2::Zero();
  if (align && pairs.size() >= 2) {
    Vec2 pm = Vec2::Zero(), qm = Vec2::Zero();
    for (const auto& [t, x] : pairs) pm += t->position, qm += x;
    pm /= static_cast<double>(pairs.size());
    qm /= static_cast<double>(pairs.size());
    double sxx = 0, sxy = 0;
    for (const auto& [t, x] : pairs) {
      const Vec2 a = t->position - pm, b = x - qm;
      sxx += a.dot(b);
      sxy += a.x() * b.y() - a.y() * b.x();
    }
    e.aligned = true;
    e.align_rotation_rad = std::atan2(sxy, sxx);
    R = rot(e.align_rotation_rad);
    tr = qm - R * pm;
    e.align_translation = tr;
  }
  for (const auto& [t, x] : pairs) {
    const Vec2 d = R * t->position + tr - x;
    const Mat2 P = R * t->covariance * R.transpose();
    const double nees = d.dot(P.ldlt().solve(d));
    e.mean_error_m += d.norm();
    e.mean_nees += nees;
    e.inside_95 += nees < kChi2_2dof_95 ? 1.0 : 0.0;
  }
  if (!pairs.empty()) {
    const double n = static_cast<double>(pairs.size());
    e.mean_error_m /= n;
    e.mean_nees /= n;
    e.inside_95 /= n;
  }
  int n_odom = 0;
  for (const BundlePose& p : r.trajectory) {
    if (!p.truth) continue;
    const Vec2 pos = R * p.pose.r + tr;
    const double th = p.pose.theta + e.align_rotation_rad;
    e.mean_position_error_m += (pos - p.truth->r).norm();
    e.mean_heading_error_rad += std::abs(wrapAngle(th - p.truth->theta));
    ++e.poses_with_truth;
    if (p.odometry) {
      e.odometry_mean_position_error_m += (p.odometry->r - p.truth->r).norm();
      e.odometry_mean_heading_error_rad += std::abs(wrapAngle(p.odometry->theta - p.truth->theta));
      ++n_odom;
    }
  }
  if (e.poses_with_truth > 0) {
    e.mean_position_error_m /= e.poses_with_truth;
    e.mean_heading_error_rad /= e.poses_with_truth;
  }
  if (n_odom > 0) {
    e.odometry_mean_position_error_m /= n_odom;
    e.odometry_mean_heading_error_rad /= n_odom;
  }
  return e;
}

nlohmann::json bundleJson(const BundleResult& r, const BundleOptions& o,
                          const std::map<int, Vec2>& truth,
                          const std::optional<BundleEvaluation>& ev) {
  using nlohmann::json;
  json j;
  const CalibrationUncertainty& c = o.calibration;
  j["settings"] = {{"corner_sigma_px", o.corner_sigma_px},
                   {"keyframe_px", o.keyframe_px},
                   {"huber_sigmas", o.huber},
                   {"edge_bias_sd_px", o.edge_bias_sd_px},
                   {"calibration_uncertainty",
                    {{"baseline_rel_sd", c.baseline_rel},
                     {"focal_rel_sd", c.focal_rel},
                     {"principal_point_sd_px", c.principal_point_px},
                     {"horizontal_misalignment_sd_px", c.horizontal_misalignment_px},
                     {"vertical_misalignment_sd_px", c.vertical_misalignment_px},
                     {"distortion_sd_px", c.residual_distortion_px}}}};
  json rig = json::object();
  const auto names = RigCorrection::names();
  const auto values = r.rig.values();
  for (int i = 0; i < 8; ++i)
    rig[names[i]] = {{"value", values[i]}, {"sd", sdOf(r.rig.covariance(i, i))}};
  j["rig_correction"] = rig;
  const StereoRig corrected = r.rig.apply(o.rig);
  j["corrected_rig"] = {{"baseline_m", corrected.baseline_m},
                        {"focal_px", corrected.focal_px},
                        {"cx", corrected.cx},
                        {"cy", corrected.cy}};
  if (r.odometry_used)
    j["odometry_drift"] = {
        {"scale_drift", r.scale_drift},
        {"scale_drift_sd", sdOf(r.drift_covariance(0, 0))},
        {"heading_drift_deg_per_m", r.heading_drift_rad_per_m * 180.0 / kPi},
        {"heading_drift_sd_deg_per_m", sdOf(r.drift_covariance(1, 1)) * 180.0 / kPi}};
  if (r.half_side_estimated)
    j["tag_half_side"] = {{"value_m", r.half_side_m}, {"sd_m", r.half_side_sd_m}};
  j["frames"] = r.frames;
  j["keyframes"] = r.keyframes;
  j["odometry_prior"] = r.odometry_used;
  j["corner_residuals"] = r.corner_residuals;
  j["iterations"] = r.iterations;
  j["converged"] = r.converged;
  j["termination"] = r.termination;
  j["reprojection_rms_px"] = {{"initial", r.initial_rms_px}, {"final", r.final_rms_px}};
  j["variance_factor"] = r.variance_factor;
  j["covariance_scale"] = r.covariance_scale;
  j["seconds"] = {{"solve", r.solve_s}, {"covariance", r.covariance_s}};
  json targets = json::object();
  for (const BundleTag& t : r.tags) {
    json tj{{"estimate", {t.position.x(), t.position.y()}},
            {"covariance",
             {{t.covariance(0, 0), t.covariance(0, 1)}, {t.covariance(1, 0), t.covariance(1, 1)}}},
            {"sqrt_trace_m", std::sqrt(std::max(0.0, t.covariance.trace()))},
            {"yaw", t.yaw},
            {"height_m", t.height_m},
            {"keyframes", t.observations}};
    const auto it = truth.find(t.id);
    if (it != truth.end() && !(ev && ev->aligned)) {
      const Vec2 d = t.position - it->second;
      tj["error_m"] = d.norm();
      tj["nees"] = d.dot(t.covariance.ldlt().solve(d));
    }
    targets[std::to_string(t.id)] = tj;
  }
  j["targets"] = targets;
  if (ev) {
    json e{{"tags_with_truth", ev->tags_with_truth},
           {"mean_error_m", ev->mean_error_m},
           {"mean_nees", ev->mean_nees},
           {"inside_95", ev->inside_95},
           {"aligned_to_truth", ev->aligned}};
    if (ev->aligned)
      e["alignment"] = {{"rotation_rad", ev->align_rotation_rad},
                        {"translation_m", {ev->align_translation.x(), ev->align_translation.y()}}};
    if (ev->poses_with_truth > 0) {
      e["trajectory"] = {{"keyframes_with_truth", ev->poses_with_truth},
                         {"mean_position_error_m", ev->mean_position_error_m},
                         {"mean_heading_error_rad", ev->mean_heading_error_rad}};
      if (r.odometry_used)
        e["odometry"] = {{"mean_position_error_m", ev->odometry_mean_position_error_m},
                         {"mean_heading_error_rad", ev->odometry_mean_heading_error_rad}};
    }
    j["evaluation"] = e;
  }
  return j;
}

bool writeBundleFiles(const std::string& dir, const BundleResult& r,
                      const std::map<int, Vec2>& truth, const nlohmann::json& json,
                      const std::optional<BundleEvaluation>& ev, std::string* why) {
  namespace fs = std::filesystem;
  if (!writeFileAtomic((fs::path(dir) / "bundle.json").string(),
                       json.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                       why))
    return false;
  auto est = csv::Writer::createAtomic((fs::path(dir) / "bundle_estimates.csv").string(), why);
  if (!est) return false;
  est->row({"tag_id", "est_x", "est_y", "cov_xx", "cov_xy", "cov_yy", "yaw", "height_m",
            "half_side_m", "keyframes", "true_x", "true_y"});
  for (const BundleTag& t : r.tags) {
    est->field(t.id).field(t.position.x()).field(t.position.y());
    est->field(t.covariance(0, 0)).field(t.covariance(0, 1)).field(t.covariance(1, 1));
    est->field(t.yaw).field(t.height_m).field(t.half_side_m).field(t.observations);
    const auto it = truth.find(t.id);
    // Truth in the estimates' frame only: a sequence aligned to it has its own frame.
    if (it != truth.end() && !(ev && ev->aligned))
      est->field(it->second.x()).field(it->second.y());
    else
      est->empty().empty();
    est->endRow();
  }
  if (!est->commit(why)) return false;
  auto tr = csv::Writer::createAtomic((fs::path(dir) / "bundle_trajectory.csv").string(), why);
  if (!tr) return false;
  tr->row({"frame", "x", "y", "theta", "sd_x", "sd_y", "sd_theta", "odom_x", "odom_y", "odom_theta",
           "true_x", "true_y", "true_theta"});
  for (const BundlePose& p : r.trajectory) {
    tr->field(p.frame).field(p.pose.r.x()).field(p.pose.r.y()).field(p.pose.theta);
    tr->field(sdOf(p.covariance(0, 0))).field(sdOf(p.covariance(1, 1)));
    tr->field(sdOf(p.covariance(2, 2)));
    if (p.odometry)
      tr->field(p.odometry->r.x()).field(p.odometry->r.y()).field(p.odometry->theta);
    else
      tr->empty().empty().empty();
    if (p.truth)
      tr->field(p.truth->r.x()).field(p.truth->r.y()).field(p.truth->theta);
    else
      tr->empty().empty().empty();
    tr->endRow();
  }
  return tr->commit(why);
}

}  // namespace nbv
