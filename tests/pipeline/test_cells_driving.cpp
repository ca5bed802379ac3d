// Cells driving with detected columns: what the gradient methods' camera does with the cells'
// own prediction and the paper's flow (travels back and forth near its start) and with the
// paper's prediction and the constant-speed flow (sweeps the targets' bearings), on the point
// world with cells of the detected columns' margin (lib/doc/rendered-study.md, "Cells driving").
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "nbv/pipeline/session.hpp"
#include "nbv/planning/planner.hpp"
#include "nbv/study/point_study.hpp"

using namespace nbv;

namespace {

/// What a gradient method's camera did in one point trial with cells of detected columns
/// (margin 0.35 px, the columns quantized exactly): how far it travelled, how far it got from
/// its start, the least bearing spread (max - min of the bearing from the camera) over the
/// targets, and the mean target error at the end.
struct Drive {
  double travel_m = 0, farthest_m = 0, least_spread_rad = 0, error_m = 0;
};

Drive cellsDrive(Method method, Prediction prediction, FlowMode flow, int trial, int iterations,
                 bool trim = true) {
  StudyOptions opt;
  opt.seed = 29;
  opt.first_trial = trial;
  opt.trials = 1;
  opt.iterations = iterations;
  opt.methods = {method};
  opt.fusions = {Fusion::Cells};
  opt.cells.margin_px = kDetectedCellMarginPx;
  opt.rho_by_fusion[Fusion::Cells] = defaultRho(Fusion::Cells);
  opt.planner.prediction = prediction;
  opt.planner.flow_mode = flow;
  opt.planner.trim = trim;
  const TrialResult t = runTrial(opt, trial, true);
  const MethodTrial& m = t.methods.at(0);
  Drive d;
  d.travel_m = m.distance_m;
  const Vec2 r0 = m.trajectory.front().r;
  for (const Pose2& p : m.trajectory) d.farthest_m = std::max(d.farthest_m, (p.r - r0).norm());
  d.least_spread_rad = std::numeric_limits<double>::infinity();
  for (const Vec2& x : t.targets) {
    double lo = 1e300, hi = -1e300;
    for (const Pose2& p : m.trajectory) {
      const double b = std::atan2(x.y() - p.r.y(), x.x() - p.r.x());
      lo = std::min(lo, b);
      hi = std::max(hi, b);
    }
    d.least_spread_rad = std::min(d.least_spread_rad, hi - lo);
  }
  const CheckpointEstimates& end = m.checkpoints.back();
  for (std::size_t i = 0; i < t.targets.size(); ++i)
    d.error_m +=
        (end.targets[i].mean - t.targets[i]).norm() / static_cast<double>(t.targets.size());
  return d;
}

}  // namespace

// Cells driving with detected columns (lib/doc/rendered-study.md, "Cells driving"): a set of cells
// widened by the margin is long in depth, and only views from other bearings shorten it. The
// cells' own prediction one step ahead is piecewise (a cut only where a pixel boundary crosses
// the set), and with the paper's flow the camera travels its budget back and forth near its
// start: the bearings it sees the targets from hardly change. The paper's prediction (eq. 8 on
// the set's moments, smooth) with the constant-speed flow goes somewhere: the camera gets away
// from its start, every target is seen over a range of bearings, and the sets end smaller. The
// dithering is reproduced with the realized goals (the heading trim off), the planner that the
// rendered study's cells rows with the cells' own prediction were measured with; the trim makes
// some of these runs travel farther, and the constant flow still ends better than it too.
TEST(CellsDriving, ConstantFlowSweepsBearingsWhereTheCellsPredictionDithers) {
  const int iterations = 1500;
  double dither_error = 0.0, trim_error = 0.0, sweep_error = 0.0;
  for (Method method : {Method::Supremum, Method::Centroid})
    for (int trial = 0; trial < 3; ++trial) {
      const Drive dither =
          cellsDrive(method, Prediction::Fusion, FlowMode::Paper, trial, iterations, false);
      const Drive trim = cellsDrive(method, Prediction::Fusion, FlowMode::Paper, trial, iterations);
      const Drive sweep =
          cellsDrive(method, Prediction::Paper, FlowMode::ConstantSpeed, trial, iterations);
      const std::string what = std::string(toString(method)) + " trial " + std::to_string(trial);
      // The cause, reproduced: a third of the budget or more travelled, never half of it away
      // from the start, the targets seen over a few milliradians.
      EXPECT_GT(dither.travel_m, 0.05) << what;
      EXPECT_LT(dither.farthest_m, 0.5 * dither.travel_m) << what;
      EXPECT_LT(dither.least_spread_rad, 0.01) << what;
      // The remedy: the whole budget, nearly all of it away from the start, every target seen
      // over more than 15 mrad.
      EXPECT_NEAR(sweep.travel_m, iterations * 1e-4, 1e-9) << what;
      EXPECT_GT(sweep.farthest_m, 0.9 * sweep.travel_m) << what;
      EXPECT_GT(sweep.least_spread_rad, 0.015) << what;
      dither_error += dither.error_m;
      trim_error += trim.error_m;
      sweep_error += sweep.error_m;
    }
  // And the estimates end better: the mean error over the six runs is less than half, and below
  // the trimmed runs' too.
  EXPECT_LT(sweep_error, 0.5 * dither_error);
  EXPECT_LT(sweep_error, trim_error);
}
