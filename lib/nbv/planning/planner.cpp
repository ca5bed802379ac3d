#include "nbv/planning/planner.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <sstream>

namespace nbv {
namespace {

double headingTowards(const Vec2& from, const Vec2& to) {
  return std::atan2(to.y() - from.y(), to.x() - from.x());
}

double minConstraint(const StereoRig& rig, const Pose2& pose,
                     const std::vector<TargetEstimate>& estimates) {
  double gmin = std::numeric_limits<double>::infinity();
  for (const auto& e : estimates) gmin = std::min(gmin, signedFovConstraint(rig, pose, e.mean));
  return gmin;
}

bool allInView(const StereoRig& rig, const Pose2& pose,
               const std::vector<TargetEstimate>& estimates) {
  for (const auto& e : estimates)
    if (!inCommonView(rig, pose.toCamera(e.mean))) return false;
  return true;
}

/// Algorithm 1: step 1 (eq. 9) in the camera frame, step 2 (eq. 14) in the global frame.
class GradientPlanner final : public Planner {
 public:
  GradientPlanner(Objective objective, const PlannerOptions& options)
      : objective_(objective), opt_(options) {
    opt_.flow.max_travel_m = opt_.step_m;
  }

  PlanResult plan(const Pose2& pose, const std::vector<TargetEstimate>& estimates) override {
    const ObjectiveTarget o = selectObjectiveTarget(objective_, pose, estimates);
    const Mat2 R = pose.R_CtoG();
    ViewGoal& goal = goal_;
    goal.p_nbv = nextBestView(opt_.rig, opt_.noise, o.prior_G, R, o.p_cam, opt_.step_m);
    goal.x_o = o.x_G;
    goal.targets.resize(estimates.size());
    for (std::size_t i = 0; i < estimates.size(); ++i) goal.targets[i] = estimates[i].mean;
    const FlowResult flow = flowToView(opt_.rig, goal, pose, opt_.flow);
    PlanResult out;
    out.pose = flow.pose;
    out.p_nbv = goal.p_nbv;
    out.predicted_trace = fusedTrace(opt_.rig, opt_.noise, o.prior_G, R, goal.p_nbv);
    out.travel_m = (flow.pose.r - pose.r).norm();
    out.min_g = flow.min_g;
    return out;
  }

 private:
  Objective objective_;
  PlannerOptions opt_;
  ViewGoal goal_;  // reused between calls: no allocation per observation
};

/// What the baselines report beside their chosen pose (out.pose): the travel, the min g at the
/// new pose, the centroid in the camera frame and the supremum's predicted fused trace.
PlanResult finishBaseline(const PlannerOptions& opt, const Pose2& pose,
                          const std::vector<TargetEstimate>& estimates, PlanResult out) {
  out.travel_m = (out.pose.r - pose.r).norm();
  out.min_g = minConstraint(opt.rig, out.pose, estimates);
  out.p_nbv = out.pose.toCamera(estimatedCentroid(estimates));
  out.predicted_trace =
      predictedFusedTrace(Objective::Supremum, opt.rig, opt.noise, out.pose, estimates)
          .value_or(std::numeric_limits<double>::quiet_NaN());
  return out;
}

/// Sec. V: a circle about the estimated centroid, always facing it.
class CircleBaseline final : public Planner {
 public:
  explicit CircleBaseline(const PlannerOptions& options) : opt_(options) {}
  PlanResult plan(const Pose2& pose, const std::vector<TargetEstimate>& estimates) override {
    const Vec2 c = estimatedCentroid(estimates);
    const Vec2 rel = pose.r - c;
    const double radius = rel.norm();
    PlanResult out;
    out.pose = pose;
    if (radius > 0.0) {
      // Counter-clockwise by the arc s / radius; the chord 2 radius sin(s / 2 radius) <= s.
      const double phi = std::atan2(rel.y(), rel.x()) + opt_.baseline_step_m / radius;
      out.pose.r = c + radius * Vec2(std::cos(phi), std::sin(phi));
    }
    out.pose.theta = headingTowards(out.pose.r, c);
    return finishBaseline(opt_, pose, estimates, out);
  }

 private:
  PlannerOptions opt_;
};

/// Sec. V: straight at the estimated centroid until one more step would put a target out of view;
/// then it stops for good and keeps observing, always facing the centroid.
class StraightBaseline final : public Planner {
 public:
  explicit StraightBaseline(const PlannerOptions& options) : opt_(options) {}
  PlanResult plan(const Pose2& pose, const std::vector<TargetEstimate>& estimates) override {
    const Vec2 c = estimatedCentroid(estimates);
    PlanResult out;
    out.pose = pose;
    const Vec2 to_c = c - pose.r;
    if (!stopped_ && to_c.norm() > opt_.baseline_step_m) {
      Pose2 next{pose.r + opt_.baseline_step_m * to_c.normalized(), 0.0};
      next.theta = headingTowards(next.r, c);
      if (allInView(opt_.rig, next, estimates))
        out.pose = next;
      else
        stopped_ = true;
    }
    out.pose.theta = headingTowards(out.pose.r, c);
    return finishBaseline(opt_, pose, estimates, out);
  }

 private:
  PlannerOptions opt_;
  bool stopped_ = false;
};

/// Greedy one-step search over reachable poses for the least predicted fused trace.
class OraclePlanner final : public Planner {
 public:
  explicit OraclePlanner(const PlannerOptions& options) : opt_(options) {}
  PlanResult plan(const Pose2& pose, const std::vector<TargetEstimate>& estimates) override {
    // Without a barrier, the oracle keeps each estimate's 3-sigma ellipse (its centre and the
    // ends of both axes) oracle_margin_px inside both images.
    guard_.clear();
    for (const auto& e : estimates) {
      const Eigen::SelfAdjointEigenSolver<Mat2> es(e.cov);
      guard_.push_back(e.mean);
      for (int a = 0; a < 2; ++a) {
        const Vec2 axis =
            3.0 * std::sqrt(std::max(es.eigenvalues()(a), 0.0)) * es.eigenvectors().col(a);
        guard_.push_back(e.mean + axis);
        guard_.push_back(e.mean - axis);
      }
    }
    auto guarded = [&](const Pose2& cand) {
      for (const Vec2& x : guard_)
        if (!inCommonView(opt_.rig, cand.toCamera(x), opt_.oracle_margin_px)) return false;
      return true;
    };
    const Vec2 c = estimatedCentroid(estimates);
    const double range = 2.0 * opt_.step_m / std::max(pose.toCamera(c).norm(), 1e-6);
    PlanResult best;
    best.pose = pose;
    best.predicted_trace = std::numeric_limits<double>::infinity();
    auto consider = [&](const Vec2& r) {
      for (int m = 0; m < opt_.oracle_headings; ++m) {
        const double frac =
            opt_.oracle_headings == 1 ? 0.0 : 2.0 * m / (opt_.oracle_headings - 1) - 1.0;
        const Pose2 cand{r, wrapAngle(pose.theta + frac * range)};
        if (!guarded(cand)) continue;
        const auto t =
            predictedFusedTrace(opt_.oracle_objective, opt_.rig, opt_.noise, cand, estimates);
        if (t && *t < best.predicted_trace) {
          best.predicted_trace = *t;
          best.pose = cand;
        }
      }
    };
    consider(pose.r);
    for (int j = 1; j <= opt_.oracle_rings; ++j)
      for (int k = 0; k < opt_.oracle_directions; ++k) {
        const double phi = 2.0 * kPi * k / opt_.oracle_directions;
        consider(pose.r + opt_.step_m * j / opt_.oracle_rings * Vec2(std::cos(phi), std::sin(phi)));
      }
    best.travel_m = (best.pose.r - pose.r).norm();
    best.min_g = minConstraint(opt_.rig, best.pose, estimates);
    best.p_nbv = best.pose.toCamera(c);
    return best;
  }

 private:
  PlannerOptions opt_;
  std::vector<Vec2> guard_;
};

}  // namespace

double defaultRho(Fusion fusion) {
  // Sweep of 50 trials x 10,000 iterations over 1e-5 ... 1e-9 (lib/doc/fusions.md, "Barrier
  // weight"): kalman: supremum best at 15 cm and ahead of both baselines over 147 of the first 150
  // mm at 1e-6; cells: supremum best at 1e-5 (lower values let it fall behind the baselines).
  // subpixel (run/replay only, not swept): as kalman, the other Gaussian filter.
  switch (fusion) {
    case Fusion::Kalman:
    case Fusion::Subpixel:
      return 1e-6;
    case Fusion::Cells:
      return kPaperRho;
  }
  return kPaperRho;
}

std::optional<Objective> objectiveOf(Method m) {
  switch (m) {
    case Method::Supremum:
      return Objective::Supremum;
    case Method::Centroid:
      return Objective::Centroid;
    case Method::Circle:
    case Method::Straight:
    case Method::Oracle:
      return std::nullopt;
  }
  return std::nullopt;
}

const char* toString(Method m) {
  switch (m) {
    case Method::Supremum:
      return "supremum";
    case Method::Centroid:
      return "centroid";
    case Method::Circle:
      return "circle";
    case Method::Straight:
      return "straight";
    case Method::Oracle:
      return "oracle";
  }
  return "?";
}

std::optional<Method> parseMethod(const std::string& name) {
  for (Method m :
       {Method::Supremum, Method::Centroid, Method::Circle, Method::Straight, Method::Oracle})
    if (name == toString(m)) return m;
  return std::nullopt;
}

std::optional<std::vector<Method>> parseMethods(const std::string& list, std::string* why) {
  std::vector<Method> out;
  std::stringstream ss(list);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto m = parseMethod(item);
    if (!m) {
      if (why)
        *why =
            "unknown method '" + item + "' (known: supremum, centroid, circle, straight, oracle)";
      return std::nullopt;
    }
    for (Method seen : out)
      if (seen == *m) {
        if (why) *why = "method '" + item + "' given twice";
        return std::nullopt;
      }
    out.push_back(*m);
  }
  if (out.empty()) {
    if (why) *why = "no method given";
    return std::nullopt;
  }
  return out;
}

bool PlannerOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  std::string sub;
  if (!rig.isValid(&sub))
    msg << sub;
  else if (!(step_m > 0.0) || !std::isfinite(step_m))
    msg << "the step must be positive, got " << step_m << " m";
  else if (!(baseline_step_m >= 0.0))
    msg << "the baseline step must be >= 0, got " << baseline_step_m;
  else if (!(noise.sigma_left > 0.0) || !(noise.sigma_right > 0.0))
    msg << "pixel sigma must be positive, got " << noise.sigma_left << ", " << noise.sigma_right;
  else if (oracle_rings < 1 || oracle_directions < 1 || oracle_headings < 1)
    msg << "the oracle needs at least one ring, direction and heading";
  else if (!flow.isValid(&sub))
    msg << sub;
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

std::unique_ptr<Planner> makePlanner(Method method, const PlannerOptions& options) {
  switch (method) {
    case Method::Supremum:
    case Method::Centroid:
      return std::make_unique<GradientPlanner>(*objectiveOf(method), options);
    case Method::Circle:
      return std::make_unique<CircleBaseline>(options);
    case Method::Straight:
      return std::make_unique<StraightBaseline>(options);
    case Method::Oracle:
      return std::make_unique<OraclePlanner>(options);
  }
  return nullptr;
}

std::optional<double> predictedFusedTrace(Objective objective, const StereoRig& rig,
                                          const PixelNoise& noise, const Pose2& pose,
                                          const std::vector<TargetEstimate>& estimates,
                                          double margin_px) {
  const Mat2 R = pose.R_CtoG();
  const int worst = mostUncertain(estimates);
  double sum = 0.0;
  for (int i = 0; i < static_cast<int>(estimates.size()); ++i) {
    const Vec2 p = pose.toCamera(estimates[i].mean);
    if (!inCommonView(rig, p, margin_px)) return std::nullopt;
    if (objective == Objective::Supremum && i != worst) continue;
    sum += fusedTrace(rig, noise, estimates[i].cov, R, p);
  }
  return objective == Objective::Supremum ? sum : sum / static_cast<double>(estimates.size());
}

Vec2 estimatedCentroid(const std::vector<TargetEstimate>& estimates) {
  Vec2 c = Vec2::Zero();
  for (const auto& e : estimates) c += e.mean;
  return estimates.empty() ? c : Vec2(c / static_cast<double>(estimates.size()));
}

}  // namespace nbv
