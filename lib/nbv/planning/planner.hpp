// Motion planners behind one interface: the paper's hybrid controller (Algorithm 1) for the
// supremum and centroid objectives, the circle and straight baselines of Sec. V, and a greedy
// one-step oracle used as a yardstick.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nbv/filter/fusion.hpp"
#include "nbv/planning/nbv.hpp"
#include "nbv/planning/potential.hpp"

namespace nbv {

/// How the camera is driven: a planning method. Supremum and Centroid are the paper's hybrid
/// controller following the next best view of that Objective; Circle and Straight are the
/// baselines of Sec. V; Oracle is the greedy one-step search (it minimizes
/// PlannerOptions::oracle_objective).
enum class Method { Supremum, Centroid, Circle, Straight, Oracle };

/// The Objective whose next best view a gradient method follows; std::nullopt for the baselines
/// and the oracle.
std::optional<Objective> objectiveOf(Method m);

/// "supremum", "centroid", "circle", "straight" or "oracle".
const char* toString(Method m);
/// The method named by toString(); std::nullopt for any other name.
std::optional<Method> parseMethod(const std::string& name);
/// Parses "supremum,centroid,..."; on an unknown name std::nullopt and *why names it.
std::optional<std::vector<Method>> parseMethods(const std::string& list, std::string* why);

/// The paper's barrier weight (Sec. V), rho of eq. (13).
constexpr double kPaperRho = 1e-5;
/// How messages name PlannerOptions::step_m ("the step, 200 mm, is larger than the scene"): a
/// phrase an application can follow with the option that sets it.
constexpr const char* kPlannerStep = "the step";
/// The default barrier weight when `fusion` drives the planner, chosen by a sweep
/// (lib/doc/fusions.md, "Barrier weight"): the paper's value lets the barrier dominate psi (units
/// m^2 against 1/m).
double defaultRho(Fusion fusion);

/// How a gradient method values a candidate view: the h of eq. (8) whose gradient gives the
/// next best view (eq. 9).
enum class Prediction {
  /// The driving fusion's own prediction (FusionMap::predictCovariance): cells from the set,
  /// subpixel from its filter with the correlated noise; for kalman it is eq. (8) itself, with
  /// the analytic gradient of eq. (10). The gradient of the others is by central differences;
  /// with FlowMode::Paper their goal is then chosen among it and goals 1, 3 and 6 steps from
  /// p_o by the pose eq. (14) reaches from each, or with sets (cells) the reached pose is turned
  /// to cut the most uncertain set (PlannerOptions::trim; lib/doc/controller.md).
  Fusion,
  /// Eq. (8)-(10) on the estimates' mean and covariance whatever the fusion (the paper's).
  Paper,
};
const char* toString(Prediction p);
std::optional<Prediction> parsePrediction(const std::string& name);

/// How the camera realizes the next best view between two observations.
enum class FlowMode {
  /// Eq. (14): the gradient flow of psi_hat on SE(2) (the paper's). It realizes the view mostly
  /// by turning (psi's lever arm |p_o|), so the camera travels about a third of the step.
  Paper,
  /// Constant speed: the camera travels exactly the step along the next best view's direction
  /// in the global frame, dr = -R (p_nbv - p_o) (eq. 9 read at a fixed heading), and then faces
  /// the middle of the estimates' bearings (the heading with the widest least margin). A step that
  /// would take an estimate out of the common field of
  /// view (closer than flow_margin_px to an image border, or nearer it where it already is)
  /// turns away in 15 degree steps, up to backwards; when none is feasible the camera stays.
  ConstantSpeed,
};
const char* toString(FlowMode f);
std::optional<FlowMode> parseFlowMode(const std::string& name);

struct PlannerOptions {
  StereoRig rig;
  PixelNoise noise;
  Prediction prediction = Prediction::Paper;
  FlowMode flow_mode = FlowMode::Paper;
  /// ConstantSpeed: every estimate stays this far inside both images.
  double flow_margin_px = 20.0;
  /// Prediction::Fusion: the central differences of h span this many steps on each side
  /// (measured on seed 29: 1 frees the stuck supremum, 10 and 30 are worse).
  double lookahead_steps = 1.0;
  /// Prediction::Fusion, FlowMode::Paper, a fusion with sets (cells): turn the pose eq. (14)
  /// reaches by the angle (under a pixel's) that puts a column boundary through the most
  /// uncertain set where the fusion predicts the most gain (lib/doc/controller.md, "The heading
  /// trim"). Off: the realized goals alone, as for subpixel.
  bool trim = true;
  double step_m = 1e-4;  ///< the most the camera travels between observations (0.1 mm)
  FlowOptions flow;      ///< eq. (14) integration; its max_travel_m is set to step_m
  /// Distance the baselines move per observation (Sec. V: they travel as far in total as the
  /// farther gradient method); at most step_m... unless set larger by the caller.
  double baseline_step_m = 1e-4;
  Objective oracle_objective = Objective::Supremum;
  int oracle_rings = 3;        ///< candidate positions: rings at step * j / rings, j = 1..rings
  int oracle_directions = 16;  ///< directions on each ring (plus staying put)
  int oracle_headings = 9;     ///< headings in theta +- 2 step / |p_c| (the centroid's range)
  /// The oracle has no barrier: it keeps every estimate's 3-sigma ellipse this far inside both
  /// images.
  double oracle_margin_px = 20.0;
  bool isValid(std::string* why = nullptr) const;
};

/// What a planner decided at one observation.
struct PlanResult {
  Pose2 pose;                  ///< the pose to observe from next
  Vec2 p_nbv = Vec2::Zero();   ///< gradient methods: the next best view p_o,k+1 (camera frame)
  double predicted_trace = 0;  ///< the objective's predicted fused trace at the decision (m^2)
  double travel_m = 0;         ///< |r_next - r|, <= step
  double min_g = 0;            ///< min_i g_i (eq. 12) at the new pose over the estimated targets
};

class Planner {
 public:
  virtual ~Planner() = default;
  /// Decides the next pose from the current one and the current estimates (non-empty).
  /// `fusion`, when given, is the fusion that made them (estimates[k] is the estimate of its
  /// k-th id) and predicts the views (PlannerOptions::prediction); without it, eq. (8)-(10).
  PlanResult plan(const Pose2& pose, const std::vector<TargetEstimate>& estimates,
                  const FusionMap* fusion = nullptr) {
    return decide(pose, estimates, fusion);
  }

 protected:
  virtual PlanResult decide(const Pose2& pose, const std::vector<TargetEstimate>& estimates,
                            const FusionMap* fusion) = 0;
};

std::unique_ptr<Planner> makePlanner(Method method, const PlannerOptions& options);

/// The predicted fused trace of an objective if the next observation were taken from `pose`,
/// without quantization: supremum, of the worst target; centroid, of the average fused covariance.
/// std::nullopt when some estimated target would be out of the common field of view (or closer
/// than margin_px to an image border).
std::optional<double> predictedFusedTrace(Objective objective, const StereoRig& rig,
                                          const PixelNoise& noise, const Pose2& pose,
                                          const std::vector<TargetEstimate>& estimates,
                                          double margin_px = 0.0);

/// The predicted trace of `objective` from `pose` as `fusion` predicts it (its predictCovariance
/// of each estimate; ids: the fusion's ids in the order of its estimates): supremum, of the
/// most uncertain estimate; centroid, the mean over the estimates. std::nullopt when a needed
/// prediction is not available (a target not in front of the rig).
std::optional<double> fusionPredictedTrace(Objective objective, const FusionMap& fusion,
                                           const std::vector<int>& ids, int worst,
                                           const Pose2& pose);

/// The estimated centroid of the targets (the baselines aim at it).
Vec2 estimatedCentroid(const std::vector<TargetEstimate>& estimates);

}  // namespace nbv
