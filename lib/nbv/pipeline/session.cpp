#include "nbv/pipeline/session.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/observation_log.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/pipeline/session_frame.hpp"
#include "nbv/viz/png.hpp"

namespace nbv {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

struct Session::Files {
  std::unique_ptr<ObservationLogWriter> observations;
  std::unique_ptr<csv::Writer> trajectory;
  std::optional<viz::Bounds> map_bounds;
};

const char* toString(Pixels p) {
  return p == Pixels::Subpixel ? "subpixel" : "integer";
}

std::optional<Pixels> parsePixels(const std::string& name) {
  if (name == "integer") return Pixels::Integer;
  if (name == "subpixel") return Pixels::Subpixel;
  return std::nullopt;
}

bool checkFusionPixels(Fusion fusion, Pixels pixels, std::string* why) {
  if (fusion != Fusion::Subpixel || pixels == Pixels::Subpixel) return true;
  if (why)
    *why = std::string(
               "the subpixel fusion needs subpixel pixels (the continuous detected "
               "columns), got ") +
           toString(pixels);
  return false;
}

bool checkDumpEvery(int every, std::string* why) {
  if (every >= 0) return true;
  if (why) *why = "the frame dump interval must be >= 0 (0: none), got " + std::to_string(every);
  return false;
}

bool SessionOptions::isValid(std::string* why) const {
  std::string local_why;
  if (!why) why = &local_why;
  if (!rig.isValid(why) || !detector.isValid(why)) return false;
  if (!cells.isValid(why)) return false;
  if (!checkFusionPixels(fusion, pixels, why)) return false;
  if (!shared.calibration.isValid("calibration_sd.", why)) return false;
  if (!(std::isfinite(shared.cell_sigma) && shared.cell_sigma > 0.0) ||
      !(std::isfinite(shared.odometry.scale_drift) && shared.odometry.scale_drift >= 0.0) ||
      !(std::isfinite(shared.odometry.heading_drift_deg_per_m) &&
        shared.odometry.heading_drift_deg_per_m >= 0.0)) {
    *why = "the shared errors' cell_sigma must be > 0 and the odometry deviations >= 0";
    return false;
  }
  std::string noise_why;
  if (!detector_noise.isValid(&noise_why)) {
    *why = detector_noise_source + ": " + noise_why;
    return false;
  }
  if (!checkDumpEvery(dump_every, why)) return false;
  PlannerOptions p = planner;
  p.rig = rig;
  p.noise = noise;
  return p.isValid(why);
}

Session::~Session() = default;

std::unique_ptr<Session> Session::create(const SessionOptions& options, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  if (!options.isValid(why)) return nullptr;
  std::unique_ptr<Session> s(new Session);
  s->opt_ = options;
  s->opt_.planner.rig = options.rig;
  s->opt_.planner.noise = options.noise;
  s->det_left_ = AprilTagDetector::create(options.detector, why);
  s->det_right_ = AprilTagDetector::create(options.detector, why);
  if (!s->det_left_ || !s->det_right_) return nullptr;
  s->track_left_ = std::make_unique<TagTracker>(*s->det_left_, options.tracker);
  s->track_right_ = std::make_unique<TagTracker>(*s->det_right_, options.tracker);
  s->planner_ = makePlanner(options.method, s->opt_.planner);
  for (Fusion f : {Fusion::Kalman, Fusion::Cells, Fusion::Subpixel}) {
    if (f == Fusion::Subpixel && options.pixels != Pixels::Subpixel) continue;
    if (f == options.fusion) s->active_ = s->fusions_.size();
    s->fusions_.push_back(
        makeFusion(f, options.rig, options.cells, options.detector_noise, options.noise));
    if (options.shared.active()) s->fusions_.back()->setSharedErrors(options.shared, options.rig);
  }
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) {
    *why = options.out_dir + ": cannot create the output folder (" + ec.message() + ")";
    return nullptr;
  }
  if (options.dump_every > 0) fs::create_directories(fs::path(options.out_dir) / "frames", ec);
  s->files_ = std::make_unique<Files>();
  s->files_->observations = ObservationLogWriter::create(
      (fs::path(options.out_dir) / "observations.csv").string(), why, options.timestamp_column);
  s->files_->trajectory =
      csv::Writer::create((fs::path(options.out_dir) / "trajectory.csv").string(), false, why);
  if (!s->files_->observations || !s->files_->trajectory) return nullptr;
  std::vector<std::string> header{"frame", "x", "y", "theta", "p_x", "p_z", "objective"};
  if (options.recommend_columns)
    for (const char* c : {"nbv_x", "nbv_y", "nbv_theta"}) header.push_back(c);
  if (options.timestamp_column) header.push_back("timestamp_ns");
  s->files_->trajectory->row(header);
  return s;
}

void Session::detectPair(const cv::Mat& left, const cv::Mat& right, std::vector<TagDetection>* dl,
                         std::vector<TagDetection>* dr) {
  const auto t0 = Clock::now();
  std::thread worker([&] { *dr = detectEye(Eye::Right, right); });
  *dl = detectEye(Eye::Left, left);
  worker.join();
  times_.detect += since(t0);
}

std::vector<TagDetection> Session::detectEye(Eye eye, const cv::Mat& image) {
  return (eye == Eye::Left ? track_left_ : track_right_)->detect(image);
}

const FusionMap* Session::fusion(Fusion f) const {
  for (const auto& m : fusions_)
    if (m->kind() == f) return m.get();
  return nullptr;
}

std::vector<TargetEstimate> Session::estimateList() const {
  std::vector<TargetEstimate> out;
  out.reserve(estimates().size());
  for (const auto& [id, e] : estimates()) out.push_back(e);
  return out;
}

double Session::meanError() const {
  double sum = 0;
  int n = 0;
  for (const auto& [id, e] : estimates()) {
    const auto t = opt_.truth.find(id);
    if (t == opt_.truth.end()) continue;
    sum += (e.mean - t->second).norm();
    ++n;
  }
  return n ? sum / n : std::nan("");
}

double Session::worstTrace() const {
  double w = std::nan("");
  for (const auto& [id, e] : estimates())
    w = std::isnan(w) ? e.cov.trace() : std::max(w, e.cov.trace());
  return w;
}

double Session::meanTrace() const {
  double sum = 0;
  for (const auto& [id, e] : estimates()) sum += e.cov.trace();
  return estimates().empty() ? std::nan("") : sum / static_cast<double>(estimates().size());
}

std::map<std::string, int> Session::rejectionsWithFusion() const {
  std::map<std::string, int> out = rejected_;
  if (fusion().rejected() > 0)
    out["rejected_by_" + std::string(toString(fusion().kind())) + "_fusion"] = fusion().rejected();
  return out;
}

bool Session::processFrame(int frame, const Pose2& pose, const cv::Mat& left, const cv::Mat& right,
                           const std::vector<TagDetection>& dl, const std::vector<TagDetection>& dr,
                           FrameReport* report, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  auto t0 = Clock::now();
  FrameReport rep;
  const std::vector<TargetEstimate> fused = fuse(frame, pose, dl, dr, &rep);
  if (!logObservations(frame, pose, rep, fused, why)) return false;
  trackFovConstraint(pose);
  times_.estimate += since(t0);

  t0 = Clock::now();
  plan(pose, &rep);
  times_.plan += since(t0);

  t0 = Clock::now();
  if (!logTrajectory(frame, pose, rep, why)) return false;
  if (!dumpFrame(frame, pose, left, right, dl, dr, rep, why)) return false;
  times_.frame_io += since(t0);
  if (report) *report = std::move(rep);
  return true;
}

std::vector<TargetEstimate> Session::fuse(int frame, const Pose2& pose,
                                          const std::vector<TagDetection>& dl,
                                          const std::vector<TagDetection>& dr, FrameReport* rep) {
  const std::vector<int>* known = opt_.known_ids ? &*opt_.known_ids : nullptr;
  rep->result = associate(dl, dr, opt_.rig, opt_.noise, pose, known,
                          opt_.detector.min_decision_margin, opt_.detector.min_border_px);
  for (const Rejection& r : rep->result.rejections) ++rejected_[toString(r.reason)];
  if (rep->result.measurements.empty()) ++frames_without_detections_;
  if (last_pose_) distance_ += (pose.r - last_pose_->r).norm();
  const bool shared = opt_.shared.active();
  const bool odometry = shared && !opt_.shared.odometry.isZero();
  if (odometry && last_pose_) pose_sensitivity_.advance(*last_pose_, pose);
  last_pose_ = pose;
  path_.push_back(pose);
  ++frames_;
  // Every fusion on the same observations; the estimate of the one in use after each.
  std::vector<TargetEstimate> fused;
  fused.reserve(rep->result.measurements.size());
  const Mat2 R = shared ? pose.R_CtoG() : Mat2::Identity();
  if (odometry)
    for (auto& fm : fusions_) fm->setPoseSensitivity(pose, pose_sensitivity_);
  for (const TagMeasurement& m : rep->result.measurements) {
    const Observation obs =
        observationOf(opt_.rig, pose, R, m, frame, shared, odometry ? &pose_sensitivity_ : nullptr);
    for (std::size_t f = 0; f < fusions_.size(); ++f)
      if (f != active_) fusions_[f]->update(m.id, obs);
    fused.push_back(fusions_[active_]->update(m.id, obs));
  }
  return fused;
}

bool Session::logObservations(int frame, const Pose2& pose, const FrameReport& rep,
                              const std::vector<TargetEstimate>& fused, std::string* why) {
  for (std::size_t i = 0; i < rep.result.measurements.size(); ++i) {
    const TagMeasurement& m = rep.result.measurements[i];
    const auto t = opt_.truth.find(m.id);
    const std::optional<Vec2> truth =
        t == opt_.truth.end() ? std::nullopt : std::optional<Vec2>(t->second);
    ObservationRow row = makeObservationRow(frame, pose, m.id, m.m, fused[i], truth);
    row.timestamp_ns = timestamp_ns_;
    if (!files_->observations->append(row, why)) return false;
  }
  return files_->observations->endFrame(why);
}

void Session::trackFovConstraint(const Pose2& pose) {
  // The barrier's quantity over the true targets (or the estimates without truth).
  auto consider = [&](const Vec2& x) {
    min_g_ = std::min(min_g_, signedFovConstraint(opt_.rig, pose, x));
  };
  if (!opt_.truth.empty())
    for (const auto& [id, x] : opt_.truth) consider(x);
  else
    for (const auto& [id, e] : estimates()) consider(e.mean);
}

void Session::plan(const Pose2& pose, FrameReport* rep) {
  if (!estimates().empty()) {
    rep->plan = planner_->plan(pose, estimateList(), &fusion());
    rep->planned = true;
  } else {
    rep->plan.pose = pose;
  }
}

bool Session::logTrajectory(int frame, const Pose2& pose, const FrameReport& rep,
                            std::string* why) {
  csv::Writer& tr = *files_->trajectory;
  tr.field(frame).field(pose.r.x()).field(pose.r.y()).field(pose.theta);
  if (rep.planned)
    tr.field(rep.plan.p_nbv.x()).field(rep.plan.p_nbv.y()).field(rep.plan.predicted_trace);
  else
    tr.empty().empty().empty();
  if (opt_.recommend_columns) {
    if (rep.planned)
      tr.field(rep.plan.pose.r.x()).field(rep.plan.pose.r.y()).field(rep.plan.pose.theta);
    else
      tr.empty().empty().empty();
  }
  if (opt_.timestamp_column) {
    if (timestamp_ns_)
      tr.field(*timestamp_ns_);
    else
      tr.empty();
  }
  tr.endRow();
  return tr.flush(why);
}

bool Session::dumpFrame(int frame, const Pose2& pose, const cv::Mat& left, const cv::Mat& right,
                        const std::vector<TagDetection>& dl, const std::vector<TagDetection>& dr,
                        const FrameReport& rep, std::string* why) {
  const bool dump = opt_.dump_every > 0 && frame % opt_.dump_every == 0;
  const bool sink = opt_.frame_sink && frame % std::max(1, opt_.frame_sink_every) == 0;
  if (!dump && !sink) return true;
  SessionFrameView view;
  view.frame = frame;
  view.pose = pose;
  view.rig = &opt_.rig;
  view.left = &left;
  view.right = &right;
  view.left_detections = &dl;
  view.right_detections = &dr;
  view.result = &rep.result;
  view.plan = rep.planned ? &rep.plan : nullptr;
  view.path = &path_;
  view.truth = &opt_.truth;
  view.fusion = &fusion();
  view.cells = fusion(Fusion::Cells);
  view.distance_m = distance_;
  const cv::Mat img = composeSessionFrame(view, &files_->map_bounds);
  std::string name = frameFileName(frame);
  if (opt_.timestamp_column && timestamp_ns_)
    name = name.substr(0, name.size() - 4) + "_" + std::to_string(*timestamp_ns_) + ".png";
  if (dump && !viz::writePng((fs::path(opt_.out_dir) / "frames" / name).string(), img, why))
    return false;
  return !sink || opt_.frame_sink(frame, img, why);
}

void Session::skipFrame(int frame, const std::string& why) {
  skipped_.emplace_back(frame, why);
}

namespace {
using nlohmann::json;

json covarianceJson(const Mat2& P) {
  return {{P(0, 0), P(0, 1)}, {P(1, 0), P(1, 1)}};
}

json detectorNoiseJson(const SessionOptions& o) {
  const DetectorNoise& dn = o.detector_noise;
  auto eye = [](const EyeNoise& e) {
    return json{{"mean_px", e.mean_px},
                {"sigma_ar_px", e.sigma_ar_px},
                {"phi", e.phi},
                {"sigma_white_px", e.sigma_white_px}};
  };
  return {{"source", o.detector_noise_source},
          {"left", eye(dn.left)},
          {"right", eye(dn.right)},
          {"sigma_bias_px", dn.sigma_bias_px},
          {"phi_bias", dn.phi_bias},
          {"step_image_px", dn.step_image_px},
          {"clock_half_size_m", dn.clock_half_size_m}};
}

}  // namespace

Observation observationOf(const StereoRig& rig, const Pose2& pose, const Mat2& R,
                          const TagMeasurement& m, int frame, bool shared,
                          const PoseSensitivity* G) {
  Observation obs{pose, m.m, frame};
  if (shared) {
    obs.shared = true;
    obs.H_shared = columnSensitivity(rig, R, m.m.p_cam, m.m.u_left, m.m.u_right,
                                     0.5 * (m.left.centre.y + m.right.centre.y), G);
  }
  return obs;
}

json sharedErrorsJson(const SharedErrors& shared, const std::string& source) {
  const CalibrationUncertainty& c = shared.calibration;
  return {{"source", source},
          {"calibration_sd",
           {{"baseline_rel", c.baseline_rel},
            {"focal_rel", c.focal_rel},
            {"principal_point_px", c.principal_point_px},
            {"vertical_misalignment_px", c.vertical_misalignment_px},
            {"horizontal_misalignment_px", c.horizontal_misalignment_px},
            {"residual_distortion_px", c.residual_distortion_px}}},
          {"odometry_sd",
           {{"scale_drift", shared.odometry.scale_drift},
            {"heading_drift_deg_per_m", shared.odometry.heading_drift_deg_per_m}}},
          {"cell_sigma", shared.cell_sigma}};
}

namespace {

/// Per target, the fusion in use: estimate, covariance, trace, updates and (with truth) the
/// error.
json targetsJson(const std::map<int, TargetEstimate>& estimates, const std::map<int, Vec2>& truth) {
  json targets = json::object();
  for (const auto& [id, e] : estimates) {
    json t{{"estimate", {e.mean.x(), e.mean.y()}},
           {"covariance", covarianceJson(e.cov)},
           {"trace", e.cov.trace()},
           {"updates", e.updates}};
    const auto tr = truth.find(id);
    if (tr != truth.end()) {
      t["truth"] = {tr->second.x(), tr->second.y()};
      t["error_m"] = (e.mean - tr->second).norm();
    }
    targets[std::to_string(id)] = t;
  }
  return targets;
}

/// The sums over one fusion's targets with truth behind its means in summary.json.
struct FusionTally {
  double err_sum = 0, q = 0, area = 0, above = 0, sqrt_trace = 0, sqrt_trace_shared = 0;
  int n = 0, nq = 0, nsets = 0, inside = 0, recoveries = 0, inside95 = 0;

  /// One target of the fusion: estimate, covariance, error, NEES and (sets) area, vertices,
  /// contains_truth, empty-set recoveries; truth may be null.
  json target(const TargetEstimate& e, const std::optional<TargetSet>& set, const Vec2* truth) {
    json t{{"estimate", {e.mean.x(), e.mean.y()}},
           {"covariance", covarianceJson(e.cov)},
           {"sqrt_trace_m", std::sqrt(std::max(e.cov.trace(), 0.0))}};
    if (set) {
      t["area_m2"] = set->area_m2;
      t["vertices"] = set->polygon.size();
      t["empty_set_recoveries"] = set->empty_recoveries;
      t["far_bounded_observations"] = set->far_bounded;
      t["margin_px"] = set->margin_px;
      recoveries += set->empty_recoveries;
    }
    if (!truth) return t;
    const Vec2 d = e.mean - *truth;
    const double v = nees(d, e.cov);
    t["error_m"] = d.norm();
    t["nees"] = std::isnan(v) ? json(nullptr) : json(v);
    err_sum += d.norm();
    sqrt_trace += std::sqrt(std::max(e.cov.trace(), 0.0));
    ++n;
    if (!std::isnan(v)) {
      q += v;
      above += v > kNeesBound ? 1 : 0;
      inside95 += v <= kNees95 ? 1 : 0;
      ++nq;
    }
    sqrt_trace_shared += std::sqrt(std::max(e.cov_shared.trace(), 0.0));
    if (set) {
      const bool in = set->contains(*truth);
      t["contains_truth"] = in;
      inside += in ? 1 : 0;
      area += set->area_m2;
      ++nsets;
    }
    return t;
  }

  /// The means over the targets with truth (NaN-free: null where there is none).
  json means(Fusion kind, int rejected, double margin_px, bool shared) const {
    json m{{"targets_with_truth", n},
           {"mean_error_m", n ? json(err_sum / n) : json(nullptr)},
           {"mean_sqrt_trace_m", n ? json(sqrt_trace / n) : json(nullptr)},
           {"mean_nees", nq ? json(q / nq) : json(nullptr)},
           {"frac_nees_above_7.38", nq ? json(above / nq) : json(nullptr)}};
    if (kind == Fusion::Subpixel) m["rejected_observations"] = rejected;
    if (shared) {
      // Only with shared errors, so that a session without them writes today's summary.
      m["frac_inside_95"] = nq ? json(static_cast<double>(inside95) / nq) : json(nullptr);
      m["mean_sqrt_trace_shared_m"] = n ? json(sqrt_trace_shared / n) : json(nullptr);
    }
    if (kind == Fusion::Cells) {
      m["frac_contains_truth"] = nsets ? json(static_cast<double>(inside) / nsets) : json(nullptr);
      m["mean_area_m2"] = nsets ? json(area / nsets) : json(nullptr);
      m["empty_set_recoveries"] = recoveries;
      m["margin_px"] = margin_px;
    }
    return m;
  }
};

}  // namespace

bool Session::finish(const nlohmann::json& extra, std::string* why) {
  json s;
  s["frames"] = frames_;
  s["method"] = toString(opt_.method);
  s["distance_m"] = distance_;
  const double err = meanError();
  s["mean_error_m"] = std::isnan(err) ? json(nullptr) : json(err);
  s["min_fov_constraint"] = frames_ ? json(min_g_) : json(nullptr);
  s["fusion"] = toString(opt_.fusion);
  s["flow"] = toString(opt_.planner.flow_mode);
  s["prediction"] = toString(opt_.planner.prediction);
  s["pixels"] = toString(opt_.pixels);
  if (opt_.pixels == Pixels::Subpixel) s["detector_noise"] = detectorNoiseJson(opt_);
  // Per target: the fusion in use at the top level, every fusion under "fusions".
  json targets = targetsJson(estimates(), opt_.truth);
  json fusion_means = json::object();
  for (const auto& fm : fusions_) {
    const std::string name = toString(fm->kind());
    FusionTally tally;
    for (const auto& [id, e] : fm->estimates()) {
      const auto tr = opt_.truth.find(id);
      targets[std::to_string(id)]["fusions"][name] =
          tally.target(e, fm->setOf(id), tr != opt_.truth.end() ? &tr->second : nullptr);
    }
    fusion_means[name] =
        tally.means(fm->kind(), fm->rejected(), opt_.cells.margin_px, opt_.shared.active());
  }
  if (opt_.shared.active()) s["shared_errors"] = sharedErrorsJson(opt_.shared, opt_.shared_source);
  s["fusion_means"] = fusion_means;
  s["targets"] = targets;
  json rej = json::object();
  for (const auto& [reason, n] : rejected_) rej[reason] = n;
  s["rejected_detections"] = rej;
  s["frames_without_detections"] = frames_without_detections_;
  json skipped = json::array();
  for (const auto& [f, w] : skipped_) skipped.push_back({{"frame", f}, {"reason", w}});
  s["skipped_frames"] = skipped;
  const double total =
      times_.render + times_.detect + times_.estimate + times_.plan + times_.frame_io;
  s["detections"] = {{"full_image", fullDetections()}, {"windows", windowDetections()}};
  s["seconds"] = {{"render", times_.render},
                  {"detect", times_.detect},
                  {"estimate", times_.estimate},
                  {"plan", times_.plan},
                  {"output", times_.frame_io}};
  if (extra.is_object()) s.update(extra);
  if (!s.contains("frames_per_second")) s["frames_per_second"] = total > 0 ? frames_ / total : 0.0;
  return writeFileAtomic((fs::path(opt_.out_dir) / "summary.json").string(),
                         s.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                         why);
}

bool endSession(Session& session, const nlohmann::json& extra, bool ok, std::string* why) {
  std::string finish_why;
  if (session.finish(extra, &finish_why)) return ok;
  if (ok && why) *why = finish_why;
  return false;
}

}  // namespace nbv
