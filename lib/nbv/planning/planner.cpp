#include "nbv/planning/planner.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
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
  const Mat2 R = pose.R_CtoG();  // one rotation for every target
  for (const auto& e : estimates) gmin = std::min(gmin, signedFovConstraint(rig, pose, R, e.mean));
  return gmin;
}

bool allInView(const StereoRig& rig, const Pose2& pose,
               const std::vector<TargetEstimate>& estimates) {
  for (const auto& e : estimates)
    if (!inCommonView(rig, pose.toCamera(e.mean))) return false;
  return true;
}

/// The least distance in pixels from a camera-frame point's columns to the image's left and right
/// borders, both eyes; -infinity behind the rig.
double columnMarginPx(const StereoRig& rig, const Vec2& p_cam) {
  if (!(p_cam.y() > 0.0)) return -std::numeric_limits<double>::infinity();
  const StereoColumns u = project(rig, p_cam);
  const double w = rig.image_width;
  return std::min({u.u_left, w - u.u_left, u.u_right, w - u.u_right});
}

double leastColumnMargin(const StereoRig& rig, const Pose2& pose,
                         const std::vector<TargetEstimate>& estimates) {
  double m = std::numeric_limits<double>::infinity();
  for (const auto& e : estimates) m = std::min(m, columnMarginPx(rig, pose.toCamera(e.mean)));
  return m;
}

/// The heading from r that bisects the bearings of the estimates (measured from `reference`):
/// the one that keeps the least angular margin to the view's edges largest.
double bisectingHeading(const Vec2& r, double reference,
                        const std::vector<TargetEstimate>& estimates) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& e : estimates) {
    const double b = wrapAngle(headingTowards(r, e.mean) - reference);
    lo = std::min(lo, b);
    hi = std::max(hi, b);
  }
  return estimates.empty() ? reference : wrapAngle(reference + 0.5 * (lo + hi));
}

/// FlowMode::ConstantSpeed: the step along `dir` (unit, global frame), facing the middle of the
/// estimates' bearings; turned away in 15 degree steps (alternating sides, up to backwards) while
/// the least column margin of the estimates would fall below min(margin_px, its current value).
/// Backing away from the targets widens every margin, so some direction is feasible wherever the
/// targets fit in the view.
Pose2 constantSpeedStep(const PlannerOptions& opt, const Pose2& pose, const Vec2& dir,
                        const std::vector<TargetEstimate>& estimates) {
  const double need =
      std::min(opt.flow_margin_px, leastColumnMargin(opt.rig, pose, estimates)) - 1e-9;
  for (int k = 0; k < 24; ++k) {
    const int turn = (k + 1) / 2 * (k % 2 == 1 ? 1 : -1);  // 0, +1, -1, +2, -2, ..., +12
    const double a = turn * kPi / 12.0;
    const Vec2 d(std::cos(a) * dir.x() - std::sin(a) * dir.y(),
                 std::sin(a) * dir.x() + std::cos(a) * dir.y());
    Pose2 next{pose.r + opt.step_m * d, 0.0};
    next.theta = bisectingHeading(next.r, pose.theta, estimates);
    if (leastColumnMargin(opt.rig, next, estimates) >= need &&
        minConstraint(opt.rig, next, estimates) > 0.0)
      return next;
  }
  return pose;
}

/// How far from p_o GradientPlanner::realizedBestView places its goals, in steps (chosen on
/// seed 29: lib/doc/controller.md, "Measurements").
constexpr double kGoalSteps[] = {1.0, 3.0, 6.0};
/// GradientPlanner::trimToBoundary leaves alone an eye where the set's image is narrower than this
/// (pixels): a nanometre at a metre, far below anything the rig resolves, and still a thousand
/// times the polygon's merge tolerance (1e-12 m), whose rounding would empty sets cut finer.
constexpr double kTrimFloorPx = 1e-6;
/// The most Newton steps GradientPlanner::trimToBoundary takes on the heading.
constexpr int kTrimIterations = 6;

/// Algorithm 1: step 1 (eq. 9) in the camera frame, step 2 (eq. 14, or the constant-speed flow)
/// in the global frame.
class GradientPlanner final : public Planner {
 public:
  GradientPlanner(Objective objective, const PlannerOptions& options)
      : objective_(objective), opt_(options) {
    opt_.flow.max_travel_m = opt_.step_m;
  }

 protected:
  PlanResult decide(const Pose2& pose, const std::vector<TargetEstimate>& estimates,
                    const FusionMap* fusion) override {
    const ObjectiveTarget o = selectObjectiveTarget(objective_, pose, estimates);
    const Mat2 R = pose.R_CtoG();
    ViewGoal& goal = goal_;
    PlanResult out;
    const bool predicting = usesFusionPrediction(estimates, fusion);
    if (!predicting || !fusionNextBestView(pose, o, *fusion, &goal.p_nbv, &out.predicted_trace)) {
      goal.p_nbv = nextBestView(opt_.rig, opt_.noise, o.prior_G, R, o.p_cam, opt_.step_m);
      out.predicted_trace = fusedTrace(opt_.rig, opt_.noise, o.prior_G, R, goal.p_nbv);
    }
    out.p_nbv = goal.p_nbv;
    if (opt_.flow_mode == FlowMode::ConstantSpeed) {
      const Vec2 dr = R * (o.p_cam - goal.p_nbv);  // realizes p_nbv at the current heading
      const double n = dr.norm();
      out.pose = n > 0.0 ? constantSpeedStep(opt_, pose, dr / n, estimates) : pose;
      out.min_g = minConstraint(opt_.rig, out.pose, estimates);
    } else {
      goal.x_o = o.x_G;
      goal.targets.resize(estimates.size());
      for (std::size_t i = 0; i < estimates.size(); ++i) goal.targets[i] = estimates[i].mean;
      FlowResult flow = flowToView(opt_.rig, goal, pose, opt_.flow);
      if (predicting)
        out.predicted_trace = realizedBestView(pose, o, *fusion, estimates, &goal, &flow);
      out.p_nbv = goal.p_nbv;
      out.pose = flow.pose;
      out.min_g = flow.min_g;
    }
    out.travel_m = (out.pose.r - pose.r).norm();
    return out;
  }

 private:
  /// Prediction::Fusion with a fusion other than kalman (whose h is eq. 8 with the analytic
  /// gradient) that made these estimates; fills ids_ (the fusion's ids, estimates order).
  bool usesFusionPrediction(const std::vector<TargetEstimate>& estimates, const FusionMap* fusion) {
    if (!fusion || opt_.prediction != Prediction::Fusion || fusion->kind() == Fusion::Kalman ||
        fusion->size() != estimates.size())
      return false;
    ids_.clear();
    for (const auto& [id, e] : fusion->estimates()) ids_.push_back(id);
    return true;
  }

  /// The objective's predicted trace if the next observation came from `at` (infinite where the
  /// fusion cannot predict it).
  double predictedAt(const FusionMap& fusion, const ObjectiveTarget& o, const Pose2& at) const {
    return fusionPredictedTrace(objective_, fusion, ids_, o.index >= 0 ? o.index : 0, at)
        .value_or(std::numeric_limits<double>::infinity());
  }

  /// Step 1 judged by where the flow really goes. Eq. (14) does not realize the next best view
  /// exactly: the barrier of eq. (13) pushes the camera too (rho / g against psi's
  /// |R p_o - x_o + r|^2 of a step's length squared), and the view it reaches is the observation's.
  /// With a fusion that has sets (cells) and PlannerOptions::trim, trimToBoundary turns the
  /// reached pose so that its view cuts the most uncertain set. Otherwise goals around p_o along
  /// the axes eq. (9) differenced, p_o +- s e_x and p_o +- s e_z, are flowed too, at s = one step
  /// (the probes of eq. 9) and kGoalSteps farther (the flow travels a step at most: a farther goal
  /// spends more of its budget and turn that way, so the goals sample the views one flow can
  /// reach); the goal whose realized pose the fusion predicts best replaces *goal's p_nbv and
  /// *flow (the first on ties: p_nbv). Returns the chosen view's predicted trace.
  double realizedBestView(const Pose2& pose, const ObjectiveTarget& o, const FusionMap& fusion,
                          const std::vector<TargetEstimate>& estimates, ViewGoal* goal,
                          FlowResult* flow) const {
    double best = predictedAt(fusion, o, flow->pose);
    if (opt_.trim) {
      const auto set = fusion.setOf(ids_.at(mostUncertain(estimates)));
      if (set && !set->polygon.empty())
        return trimToBoundary(o, fusion, set->polygon, estimates, best, flow);
    }
    Vec2 chosen = goal->p_nbv;
    for (const double steps : kGoalSteps) {
      const double s = steps * opt_.step_m;
      for (const Vec2& dp : {Vec2(s, 0.0), Vec2(-s, 0.0), Vec2(0.0, s), Vec2(0.0, -s)}) {
        goal->p_nbv = o.p_cam + dp;
        const FlowResult f = flowToView(opt_.rig, *goal, pose, opt_.flow);
        const double v = predictedAt(fusion, o, f.pose);
        if (v < best * (1.0 - 1e-9)) {
          best = v;
          chosen = goal->p_nbv;
          *flow = f;
        }
      }
    }
    goal->p_nbv = chosen;
    return best;
  }

  /// The heading trim (cells; lib/doc/controller.md, "The heading trim"). With the exact
  /// quantization the sets become slivers far narrower than a pixel, and an observation teaches
  /// something only where a column boundary of its view crosses the set; from the pose eq. (14)
  /// reaches that is a matter of chance. Turning the camera by delta moves the set's image nearly
  /// rigidly, by about -f (1 + (x/z)^2) delta px in both eyes, and a thousandth of a radian spans
  /// a pixel, so some turn within a pixel's angle lands a boundary wherever the observation
  /// teaches most. Eye e's image of the set spans [lo_e, hi_e] (its vertices' columns) from the
  /// reached pose; for each position q in {lo + w/4, (lo + hi)/2, hi - w/4}, w = hi - lo, the
  /// turn that brings the nearest column boundary c = round(q) onto q solves
  ///   m_e(theta + delta) = m_e(theta) + (c - q),    m_e = (lo_e + hi_e) / 2            (TR1)
  /// by Newton steps on delta (a numerical slope). The trimmed pose keeps eq. (14)'s position, so
  /// the travel is the flow's; it must keep every target in the common field of view. The trim
  /// the fusion predicts best replaces flow->pose when it beats the reached pose (the centre for
  /// the exact cells, whose halving minimizes the expected second moment; with a margin the cut
  /// falls a margin off the boundary and the prediction picks). An eye where the set is narrower
  /// than kTrimFloorPx is left alone. Returns the chosen view's predicted trace.
  double trimToBoundary(const ObjectiveTarget& o, const FusionMap& fusion,
                        const std::vector<Vec2>& polygon,
                        const std::vector<TargetEstimate>& estimates, double current,
                        FlowResult* flow) const {
    const Pose2 reached = flow->pose;
    double lo0[2], hi0[2];
    if (!columnSpan(opt_.rig, reached, polygon, Vec2::Zero(), lo0, hi0)) return current;
    double best = current;
    for (int e = 0; e < 2; ++e) {
      const double w = hi0[e] - lo0[e];
      if (!(w >= kTrimFloorPx)) continue;
      const double m0 = 0.5 * (lo0[e] + hi0[e]);
      double lo[2], hi[2];
      const auto mid = [&](double delta) {  // m_e from the reached position, turned by delta
        if (!columnSpan(opt_.rig, Pose2{reached.r, reached.theta + delta}, polygon, Vec2::Zero(),
                        lo, hi))
          return std::numeric_limits<double>::quiet_NaN();
        return 0.5 * (lo[e] + hi[e]);
      };
      const double h = 1e-7;  // rad: 1e-4 px, and still far above rounding
      const double slope = (mid(h) - m0) / h;
      if (!std::isfinite(slope) || slope == 0.0) continue;
      for (const double q : {lo0[e] + 0.25 * w, m0, hi0[e] - 0.25 * w}) {
        const double goal_mid = m0 + (std::round(q) - q);  // (TR1)
        double delta = 0.0, m = m0;
        for (int it = 0; it < kTrimIterations && std::abs(m - goal_mid) > 1e-3 * w; ++it) {
          delta += (goal_mid - m) / slope;
          m = mid(delta);
          if (!std::isfinite(m)) break;
        }
        if (!(std::abs(m - goal_mid) <= 1e-3 * w)) continue;
        const Pose2 trimmed{reached.r, wrapAngle(reached.theta + delta)};
        const double g = minConstraint(opt_.rig, trimmed, estimates);
        if (!(g > 0.0)) continue;
        const double v = predictedAt(fusion, o, trimmed);
        if (v < best * (1.0 - 1e-9)) {
          best = v;
          flow->pose = trimmed;
          flow->min_g = g;
        }
      }
    }
    return best;
  }

  /// Eq. (9) with the fusion's own h (Prediction::Fusion, any fusion but kalman, whose h is
  /// eq. 8 with the analytic gradient): h(p) is the objective's predicted trace from the pose
  /// that puts the objective's target at p at the current heading, r = x_o - R p; its gradient
  /// by central differences over lookahead_steps steps. False (use eq. 8-10) where the
  /// prediction is missing or flat.
  bool fusionNextBestView(const Pose2& pose, const ObjectiveTarget& o, const FusionMap& fusion,
                          Vec2* p_nbv, double* predicted) {
    const Mat2 R = pose.R_CtoG();
    auto h = [&](const Vec2& p) {
      return fusionPredictedTrace(objective_, fusion, ids_, o.index >= 0 ? o.index : 0,
                                  Pose2{o.x_G - R * p, pose.theta});
    };
    const double d = opt_.lookahead_steps * opt_.step_m;
    const auto xp = h(o.p_cam + Vec2(d, 0.0)), xm = h(o.p_cam - Vec2(d, 0.0));
    const auto zp = h(o.p_cam + Vec2(0.0, d)), zm = h(o.p_cam - Vec2(0.0, d));
    if (!xp || !xm || !zp || !zm) return false;
    const Vec2 g((*xp - *xm) / (2.0 * d), (*zp - *zm) / (2.0 * d));
    const double n = g.norm();
    // Flat (no view within a step changes the prediction, as where a cell holds the whole set):
    // no direction from it; eq. (8)-(10) on the moments gives one.
    const double scale = std::max({std::abs(*xp), std::abs(*xm), std::abs(*zp), std::abs(*zm)});
    if (!(n * d > 1e-9 * scale) || !std::isfinite(n)) return false;
    *p_nbv = o.p_cam - (opt_.step_m / n) * g;
    const auto at = h(*p_nbv);
    *predicted = at ? *at : std::numeric_limits<double>::quiet_NaN();
    return true;
  }

  Objective objective_;
  PlannerOptions opt_;
  ViewGoal goal_;         // reused between calls: no allocation per observation
  std::vector<int> ids_;  // the fusion's ids, estimates order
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
  PlanResult decide(const Pose2& pose, const std::vector<TargetEstimate>& estimates,
                    const FusionMap* /*fusion*/) override {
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
  PlanResult decide(const Pose2& pose, const std::vector<TargetEstimate>& estimates,
                    const FusionMap* /*fusion*/) override {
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
  PlanResult decide(const Pose2& pose, const std::vector<TargetEstimate>& estimates,
                    const FusionMap* /*fusion*/) override {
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

const char* toString(Prediction p) {
  return p == Prediction::Fusion ? "fusion" : "paper";
}

std::optional<Prediction> parsePrediction(const std::string& name) {
  for (Prediction p : {Prediction::Fusion, Prediction::Paper})
    if (name == toString(p)) return p;
  return std::nullopt;
}

const char* toString(FlowMode f) {
  return f == FlowMode::Paper ? "paper" : "constant";
}

std::optional<FlowMode> parseFlowMode(const std::string& name) {
  for (FlowMode f : {FlowMode::Paper, FlowMode::ConstantSpeed})
    if (name == toString(f)) return f;
  return std::nullopt;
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
  else if (!(lookahead_steps > 0.0) || !std::isfinite(lookahead_steps))
    msg << "the prediction's lookahead must be positive, got " << lookahead_steps << " steps";
  else if (!(flow_margin_px >= 0.0) || !std::isfinite(flow_margin_px))
    msg << "the flow's margin must be >= 0, got " << flow_margin_px << " px";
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

std::optional<double> fusionPredictedTrace(Objective objective, const FusionMap& fusion,
                                           const std::vector<int>& ids, int worst,
                                           const Pose2& pose) {
  if (objective == Objective::Supremum) {
    const auto P = fusion.predictCovariance(ids.at(worst), pose);
    return P ? std::optional<double>(P->trace()) : std::nullopt;
  }
  const Mat2 R = pose.R_CtoG();  // one rotation for every target
  double sum = 0.0;
  for (int id : ids) {
    const auto P = fusion.predictCovarianceAt(id, pose, R);
    if (!P) return std::nullopt;
    sum += P->trace();
  }
  return ids.empty() ? 0.0 : sum / static_cast<double>(ids.size());
}

Vec2 estimatedCentroid(const std::vector<TargetEstimate>& estimates) {
  Vec2 c = Vec2::Zero();
  for (const auto& e : estimates) c += e.mean;
  return estimates.empty() ? c : Vec2(c / static_cast<double>(estimates.size()));
}

}  // namespace nbv
