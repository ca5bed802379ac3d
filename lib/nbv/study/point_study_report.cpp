#include "nbv/study/point_study_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/world_file.hpp"
#include "nbv/stereo/stereo_rig.hpp"
#include "nbv/viz/map.hpp"
#include "nbv/viz/plot.hpp"
#include "nbv/viz/png.hpp"

namespace nbv {
namespace fs = std::filesystem;
using nlohmann::json;

cv::Scalar methodColor(Method m) {
  switch (m) {
    case Method::Supremum:
      return viz::colors::kBlue;
    case Method::Centroid:
      return viz::colors::kGreen;
    case Method::Circle:
      return viz::colors::kOrange;
    case Method::Straight:
      return viz::colors::kRed;
    case Method::Oracle:
      return viz::colors::kPurple;
  }
  return viz::colors::kBlack;
}

namespace {

const double kReportDistances[] = {0.025, 0.05, 0.10, 0.15};

json parametersJson(const StudyOptions& o) {
  json methods = json::array();
  for (Method m : o.methods) methods.push_back(toString(m));
  json fusions = json::array(), rho = json::object();
  for (Fusion f : o.fusions) {
    fusions.push_back(toString(f));
    rho[toString(f)] = o.rhoFor(f);
  }
  const StereoRig& rig = o.planner.rig;
  json p = {{"nbv_version", NBV_VERSION},
            {"trials", o.trials},
            {"first_trial", o.first_trial},
            {"iterations", o.iterations},
            {"targets", o.targets},
            {"seed", o.seed},
            {"methods", methods},
            {"fusions", fusions},
            {"rho_by_fusion", rho},
            {"cell_margin_px", o.cells.margin_px},
            {"cell_max_range_m", o.cells.max_range_m},
            {"cell_max_vertices", o.cells.max_vertices},
            {"cell_history", o.cells.history},
            {"cell_recovery_widen_px", o.cells.recovery_widen_px},
            {"step_m", o.planner.step_m},
            {"sigma_left_px", o.planner.noise.sigma_left},
            {"sigma_right_px", o.planner.noise.sigma_right},
            {"rho", o.planner.flow.rho},
            {"image_width", rig.image_width},
            {"image_height", rig.image_height},
            {"focal_px", rig.focal_px},
            {"cx", rig.cx},
            {"cy", rig.cy},
            {"baseline_m", rig.baseline_m},
            {"start_distance_m", o.start_distance_m},
            {"cluster_radius_m", o.cluster_radius_m},
            {"grid_m", o.grid_m},
            {"snapshot_every", o.snapshot_every},
            {"oracle_objective", toString(o.planner.oracle_objective)}};
  // Written only where they differ from the paper's, so that files of the paper's
  // configuration (and of studies from before these options) stay as they were.
  if (o.planner.flow_mode != FlowMode::Paper) p["flow"] = toString(o.planner.flow_mode);
  const bool any_predicting =
      std::any_of(o.fusions.begin(), o.fusions.end(), [](Fusion f) { return f != Fusion::Kalman; });
  if (any_predicting && o.planner.prediction != Prediction::Paper)
    p["prediction"] = toString(o.planner.prediction);
  if (!o.world.isIdeal()) p["error_world"] = worldJson(o.world);
  return p;
}

bool optionsFromJson(const json& p, StudyOptions* o, std::string* why) {
  try {
    o->trials = jsonInt(p, "trials");
    o->first_trial = jsonInt(p, "first_trial");
    o->iterations = jsonInt(p, "iterations");
    o->targets = jsonInt(p, "targets");
    o->seed = p.at("seed");
    o->methods.clear();
    for (const auto& m : p.at("methods")) o->methods.push_back(parseMethod(m).value());
    o->fusions.clear();
    for (const auto& f : p.at("fusions")) o->fusions.push_back(parseFusion(f).value());
    o->rho_by_fusion.clear();
    for (const auto& [name, v] : p.at("rho_by_fusion").items())
      o->rho_by_fusion[parseFusion(name).value()] = jsonNumber(p["rho_by_fusion"], name.c_str());
    o->cells.margin_px = jsonNumber(p, "cell_margin_px");
    o->cells.max_range_m = jsonNumber(p, "cell_max_range_m");
    o->cells.max_vertices = jsonInt(p, "cell_max_vertices");
    o->cells.history = jsonInt(p, "cell_history");
    o->cells.recovery_widen_px = jsonNumber(p, "cell_recovery_widen_px");
    o->planner.step_m = jsonNumber(p, "step_m");
    o->planner.noise.sigma_left = jsonNumber(p, "sigma_left_px");
    o->planner.noise.sigma_right = jsonNumber(p, "sigma_right_px");
    o->planner.flow.rho = jsonNumber(p, "rho");
    o->planner.rig.image_width = jsonInt(p, "image_width");
    o->planner.rig.image_height = jsonInt(p, "image_height");
    o->planner.rig.focal_px = jsonNumber(p, "focal_px");
    o->planner.rig.cx = jsonNumber(p, "cx");
    o->planner.rig.cy = jsonNumber(p, "cy");
    o->planner.rig.baseline_m = jsonNumber(p, "baseline_m");
    o->start_distance_m = jsonNumber(p, "start_distance_m");
    o->cluster_radius_m = jsonNumber(p, "cluster_radius_m");
    o->grid_m = jsonNumber(p, "grid_m");
    o->snapshot_every = jsonInt(p, "snapshot_every");
    o->planner.oracle_objective = parseObjective(p.at("oracle_objective")).value();
    o->planner.flow_mode = parseFlowMode(p.value("flow", "paper")).value();
    o->planner.prediction = parsePrediction(p.value("prediction", "paper")).value();
    o->world = World::ideal();
    if (p.contains("error_world")) {
      const auto w = worldFromJson(p["error_world"], why);
      if (!w) return false;
      o->world = *w;
    }
    return true;
  } catch (const std::exception& e) {
    if (why) *why = std::string("bad study parameters: ") + e.what();
    return false;
  }
}

struct Files {
  std::string dir;
  std::string* why;
  std::unique_ptr<csv::Writer> open(const std::string& name,
                                    const std::vector<std::string>& header) {
    auto w = csv::Writer::createAtomic((fs::path(dir) / name).string(), why);
    if (w) w->row(header);
    return w;
  }
};

std::string curveName(const MethodCurve& c, bool with_fusion) {
  return with_fusion ? std::string(toString(c.method)) + " (" + toString(c.fusion) + ")"
                     : std::string(toString(c.method));
}

/// Fig. 5 of one fusion: 3-sigma ellipses (and, for set fusions, the sets) of one target every
/// snapshot_every observations (first method, the target worst localized at the start), the
/// final one in red.
bool writeFig5(const std::string& path, const StudyOptions& o, const TrialResult& t0,
               const MethodTrial& m0, std::string* why) {
  if (m0.snapshots.size() < 2) return true;
  const bool sets = m0.snapshot_sets.size() == m0.snapshots.size();
  const auto& initial = m0.snapshots.front().second;
  std::size_t target = 0;
  for (std::size_t i = 1; i < initial.size(); ++i)
    if (initial[i].cov.trace() > initial[target].cov.trace()) target = i;
  viz::Bounds zoom = viz::ellipseBounds(t0.targets[target], Mat2::Zero(), 0.0);
  for (std::size_t s = 1; s < m0.snapshots.size(); ++s) {
    const TargetEstimate& e = m0.snapshots[s].second[target];
    const viz::Bounds b = viz::ellipseBounds(e.mean, e.cov, 3.0);
    zoom.include(Vec2(b.x_min, b.y_min));
    zoom.include(Vec2(b.x_max, b.y_max));
    if (sets)
      for (const Vec2& v : m0.snapshot_sets[s][target]) zoom.include(v);
  }
  viz::TopDownMap z(zoom.padded(0.1), 800, 800);
  z.drawTitle(std::string(toString(m0.method)) + ", " + toString(m0.fusion) + ": target " +
              std::to_string(target) + " of trial 0");
  z.drawGrid();
  for (std::size_t s = 1; s < m0.snapshots.size(); ++s) {
    const bool last = s + 1 == m0.snapshots.size();
    const TargetEstimate& e = m0.snapshots[s].second[target];
    const cv::Scalar color = last ? viz::colors::kRed : viz::colors::kBlack;
    if (sets) z.drawPolygon(m0.snapshot_sets[s][target], color, true, last ? 2 : 1);
    z.drawEstimate(e.mean, e.cov, 3.0, color,
                   last ? viz::Marker::FilledTriangle : viz::Marker::Plus, 10, last ? 2 : 1);
  }
  z.drawTrueTarget(t0.targets[target], viz::colors::kBlue, 18);
  std::vector<viz::LegendEntry> legend{
      {"3-sigma every " + std::to_string(o.snapshot_every) + " obs.", viz::colors::kBlack}};
  if (sets) legend.push_back({"set (cell intersection)", viz::colors::kBlack, true, true});
  legend.push_back({"final estimate", viz::colors::kRed});
  legend.push_back({"ground truth", viz::colors::kBlue, false, false, viz::Marker::Cross});
  z.drawLegend(legend, z.emptiestCorner(legend));
  z.drawScaleBar();
  return viz::writePng(path, z.image(), why);
}

}  // namespace

std::vector<viz::Series> fig4Series(const std::vector<MethodCurve>& curves, const StudyOptions& o,
                                    std::size_t trials_run, bool trials_panel) {
  const bool several = o.fusions.size() > 1;
  std::vector<viz::Series> series;
  for (const MethodCurve& c : curves) {
    viz::Series s{curveName(c, several), {}, {}, methodColor(c.method)};
    s.dashed = c.fusion != o.fusions.front();
    for (std::size_t j = 0; j < c.mean_error.size() && j < c.trials.size() && c.trials[j] > 0 &&
                            static_cast<double>(j) * o.grid_m <= 0.15 + 1e-12;
         ++j) {
      s.x.push_back(static_cast<double>(j) * o.grid_m);
      s.y.push_back(trials_panel ? 100.0 * c.trials[j] / static_cast<double>(trials_run)
                                 : c.mean_error[j]);
    }
    series.push_back(std::move(s));
  }
  return series;
}

namespace {

bool writeFigures(const std::string& dir, const StudyOptions& o, std::size_t trials_run,
                  const TrialResult* first, const std::vector<MethodCurve>& curves,
                  std::string* why) {
  // Fig. 4: mean error against distance over the first 15 cm; solid = the first fusion (the
  // paper's filter by default), dashed = the others. The fusions' errors differ by orders of
  // magnitude: a log error axis.
  const std::vector<viz::Series> series = fig4Series(curves, o, trials_run, false);
  viz::PlotOptions po;
  po.title = "Mean target error vs distance (" + std::to_string(trials_run) + " trials)";
  po.x_label = "distance traveled [cm]";
  po.y_label = "mean error per target [mm], log scale";
  po.x_scale = 100.0;
  po.y_scale = 1000.0;
  po.x_min = 0.0;
  po.x_max = 15.0;
  po.log_y = true;
  // Below: the share of the trials each point averages (a curve steps where a trial stops).
  viz::PlotOptions pt = po;
  pt.title = "Trials averaged at each distance";
  pt.y_label = "trials [%]";
  pt.y_scale = 1.0;
  pt.y_min = 0.0;
  pt.y_max = 100.0;
  pt.log_y = false;
  pt.legend = false;
  pt.height = 260;
  const cv::Mat errors = viz::linePlot(series, po);
  const cv::Mat shares = viz::linePlot(fig4Series(curves, o, trials_run, true), pt);
  cv::Mat fig4;
  cv::vconcat(errors, shares, fig4);
  viz::relocateText(errors, fig4, {0, 0});
  viz::relocateText(shares, fig4, {0, errors.rows});
  if (!viz::writePng((fs::path(dir) / "fig4_error_vs_distance.png").string(), fig4, why))
    return false;

  if (!first || first->methods.empty() || first->methods[0].trajectory.empty()) return true;
  const TrialResult& t0 = *first;
  // Fig. 3: the camera trajectories of the first trial and the true targets.
  std::vector<Vec2> pts(t0.targets);
  for (const MethodTrial& m : t0.methods)
    for (const Pose2& p : m.trajectory) pts.push_back(p.r);
  viz::TopDownMap map(viz::boundsOf(pts, 0.25), 900, 700);
  map.drawTitle("Camera trajectories, trial 0");
  map.drawGrid();
  const bool several = o.fusions.size() > 1;
  std::vector<viz::LegendEntry> legend;
  for (const MethodTrial& m : t0.methods) {
    const bool dashed = m.fusion != o.fusions.front();
    map.drawPath(m.trajectory, methodColor(m.method), dashed);
    legend.push_back({several ? std::string(toString(m.method)) + " (" + toString(m.fusion) + ")"
                              : std::string(toString(m.method)),
                      methodColor(m.method), true, dashed});
  }
  for (const Vec2& x : t0.targets) map.drawTrueTarget(x, viz::colors::kBlack);
  map.drawCamera(t0.methods[0].trajectory.front(), o.planner.rig, 0.3, viz::colors::kGray);
  legend.push_back({"true target", viz::colors::kBlack, false, false, viz::Marker::Cross});
  map.drawLegend(legend, map.emptiestCorner(legend));
  map.drawScaleBar();
  if (!viz::writePng((fs::path(dir) / "fig3_trajectories.png").string(), map.image(), why))
    return false;
  // Fig. 5 per fusion: fig5_ellipses.png for the first, fig5_<fusion>.png for the others.
  const std::size_t nm = o.methods.size();
  for (std::size_t f = 0; f < o.fusions.size() && f * nm < t0.methods.size(); ++f) {
    const std::string name =
        f == 0 ? "fig5_ellipses.png" : std::string("fig5_") + toString(o.fusions[f]) + ".png";
    if (!writeFig5((fs::path(dir) / name).string(), o, t0, t0.methods[f * nm], why)) return false;
  }
  return true;
}

json optionalNumber(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json methodJson(const MethodCurve& c, const StudyOptions& o, std::size_t trials_run) {
  json m;
  json at = json::object();
  for (double d : kReportDistances) {
    const double e = c.errorAt(d, o.grid_m);
    at[csv::formatDouble(d * 100) + "cm"] = optionalNumber(e);
  }
  m["mean_error_m_at"] = at;
  m["final_error_m"] = c.mean_final_error_m;
  m["distance_m"] = c.mean_distance_m;
  m["out_of_view_observations"] = c.out_of_view;
  m["min_fov_constraint"] = c.min_g;
  m["max_step_m"] = c.max_step_m;
  m["seconds"] = c.seconds;
  m["seconds_per_iteration"] =
      c.seconds / (static_cast<double>(o.iterations) *
                   static_cast<double>(std::max<std::size_t>(trials_run, 1)));
  return m;
}

json consistencyJson(const MethodCurve& c) {
  json out = json::object();
  for (const CheckpointStats& cs : c.checkpoints) {
    json k{{"targets", cs.targets},
           {"mean_error_m", cs.targets ? json(cs.mean_error_m) : json(nullptr)},
           {"mean_sqrt_trace_m", cs.targets ? json(cs.mean_sqrt_trace_m) : json(nullptr)},
           {"mean_nees", cs.targets > cs.nees_undefined ? json(cs.mean_nees) : json(nullptr)},
           {"frac_nees_above_7.38",
            cs.targets > cs.nees_undefined ? json(cs.frac_nees_above) : json(nullptr)},
           {"nees_undefined", cs.nees_undefined},
           {"frac_contains_truth", cs.frac_contains >= 0 ? json(cs.frac_contains) : json(nullptr)},
           {"mean_area_m2", cs.mean_area_m2 >= 0 ? json(cs.mean_area_m2) : json(nullptr)}};
    out[cs.label] = k;
  }
  return out;
}

/// Everything but the raw files: curves, summary and figures from sorted results.
bool writeReports(const std::string& dir, const StudyOptions& o, std::size_t trials_run,
                  const TrialResult* first, const std::vector<MethodCurve>& curves,
                  double wall_seconds, std::string* why, bool stopped_early) {
  Files files{dir, why};
  {
    auto w = files.open("error_vs_distance.csv",
                        {"method", "fusion", "distance_m", "mean_error_m", "trials"});
    if (!w) return false;
    for (const MethodCurve& c : curves)
      for (std::size_t j = 0; j < c.mean_error.size(); ++j)
        w->field(toString(c.method))
            .field(toString(c.fusion))
            .field(static_cast<double>(j) * o.grid_m)
            .field(c.mean_error[j])
            .field(c.trials[j])
            .endRow();
    if (!w->commit(why)) return false;
  }
  json summary;
  summary["parameters"] = parametersJson(o);
  summary["trials_run"] = trials_run;
  summary["stopped_early"] = stopped_early;
  summary["wall_seconds"] = wall_seconds;
  // "methods": the first fusion's (the paper's filter by default), as before fusions existed;
  // "fusions": every fusion's, with the consistency report per checkpoint.
  json methods = json::object(), fusions = json::object();
  for (const MethodCurve& c : curves) {
    json m = methodJson(c, o, trials_run);
    if (c.fusion == o.fusions.front()) methods[toString(c.method)] = m;
    m["consistency"] = consistencyJson(c);
    m["empty_set_recoveries"] = c.empty_recoveries;
    fusions[toString(c.fusion)][toString(c.method)] = m;
  }
  summary["methods"] = methods;
  summary["methods_fusion"] = toString(o.fusions.front());
  summary["fusions"] = fusions;
  if (!writeFileAtomic((fs::path(dir) / "summary.json").string(),
                       summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                       why))
    return false;
  return writeFigures(dir, o, trials_run, first, curves, why);
}

/// trials/targets.csv: trial,target,x,y.
void writeTargetRows(const TrialResult& t, csv::Writer* w) {
  for (std::size_t i = 0; i < t.targets.size(); ++i)
    w->field(t.trial)
        .field(static_cast<int>(i))
        .field(t.targets[i].x())
        .field(t.targets[i].y())
        .endRow();
}

/// trials/methods.csv: one row per trial, method and fusion.
void writeMethodRows(const TrialResult& t, csv::Writer* w) {
  for (const MethodTrial& m : t.methods)
    w->field(t.trial)
        .field(toString(m.method))
        .field(toString(m.fusion))
        .field(m.distance_m)
        .field(m.final_error_m)
        .field(static_cast<std::int64_t>(m.out_of_view))
        .field(m.min_g)
        .field(m.max_step_m)
        .field(m.seconds)
        .field(m.empty_recoveries)
        .endRow();
}

/// trials/errors.csv: the error on the distance grid.
void writeErrorRows(const TrialResult& t, csv::Writer* w) {
  for (const MethodTrial& m : t.methods)
    for (std::size_t j = 0; j < m.error_on_grid.size(); ++j)
      w->field(t.trial)
          .field(toString(m.method))
          .field(toString(m.fusion))
          .field(static_cast<int>(j))
          .field(m.error_on_grid[j])
          .endRow();
}

/// trajectories.csv: trial,method,fusion,k,x,y,theta.
void writeTrajectoryRows(const TrialResult& t, csv::Writer* w) {
  for (const MethodTrial& m : t.methods)
    for (std::size_t k = 0; k < m.trajectory.size(); ++k)
      w->field(t.trial)
          .field(toString(m.method))
          .field(toString(m.fusion))
          .field(static_cast<int>(k))
          .field(m.trajectory[k].r.x())
          .field(m.trajectory[k].r.y())
          .field(m.trajectory[k].theta)
          .endRow();
}

/// snapshots.csv (the estimates every snapshot_every observations) and snapshot_sets.csv (the
/// sets' vertices at the same observations).
void writeSnapshotRows(const TrialResult& t, csv::Writer* ts, csv::Writer* tv) {
  for (const MethodTrial& m : t.methods)
    for (std::size_t s = 0; s < m.snapshots.size(); ++s) {
      const char* name = toString(m.method);
      const char* fusion = toString(m.fusion);
      const auto& [k, est] = m.snapshots[s];
      for (std::size_t i = 0; i < est.size(); ++i)
        ts->field(t.trial)
            .field(name)
            .field(fusion)
            .field(k)
            .field(static_cast<int>(i))
            .field(est[i].mean.x())
            .field(est[i].mean.y())
            .field(est[i].cov(0, 0))
            .field(est[i].cov(0, 1))
            .field(est[i].cov(1, 1))
            .endRow();
      if (s < m.snapshot_sets.size())
        for (std::size_t i = 0; i < m.snapshot_sets[s].size(); ++i)
          for (std::size_t v = 0; v < m.snapshot_sets[s][i].size(); ++v)
            tv->field(t.trial)
                .field(name)
                .field(fusion)
                .field(k)
                .field(static_cast<int>(i))
                .field(static_cast<int>(v))
                .field(m.snapshot_sets[s][i][v].x())
                .field(m.snapshot_sets[s][i][v].y())
                .endRow();
    }
}

/// estimates.csv: every target's estimate at every checkpoint, with its truth.
void writeEstimateRows(const TrialResult& t, csv::Writer* w) {
  for (const MethodTrial& m : t.methods)
    for (const CheckpointEstimates& c : m.checkpoints)
      for (std::size_t i = 0; i < c.targets.size() && i < t.targets.size(); ++i) {
        const TargetEstimate& e = c.targets[i];
        w->field(t.trial)
            .field(toString(m.method))
            .field(toString(m.fusion))
            .field(c.label)
            .field(c.distance_m)
            .field(static_cast<int>(i))
            .field(t.targets[i].x())
            .field(t.targets[i].y())
            .field(e.mean.x())
            .field(e.mean.y())
            .field(e.cov(0, 0))
            .field(e.cov(0, 1))
            .field(e.cov(1, 1));
        if (c.contains_truth[i] >= 0)
          w->field(c.area_m2[i]).field(c.contains_truth[i]);
        else
          w->empty().empty();
        w->endRow();
      }
}

/// A row of trials/world.csv: trial t's draw of the world (the true rig, its eye rotations and
/// distortion, the odometry's drift).
void writeWorldRow(const StudyOptions& o, int trial, csv::Writer* w) {
  const auto d = trialWorld(o, trial);
  if (!d) return;
  const StereoRig& r = d->truth;
  w->field(trial)
      .field(r.baseline_m)
      .field(r.focal_px)
      .field(r.cx)
      .field(r.cy)
      .field(d->rig.right_pitch_rad)
      .field(d->rig.right_yaw_rad)
      .field(d->rig.k1)
      .field(d->scale_drift)
      .field(d->heading_drift_rad_per_m * 180.0 / kPi)
      .endRow();
}

}  // namespace

struct StudyWriter::RawFiles {
  // The per-trial files, opened before any is written, committed at the end.
  std::unique_ptr<csv::Writer> methods, errors, targets, trajectories, snapshots, sets, estimates;
  std::unique_ptr<csv::Writer> world;  ///< trials/world.csv, in a world that is not ideal
  std::vector<csv::Writer*> all() const {
    std::vector<csv::Writer*> w{methods.get(),   errors.get(), targets.get(),  trajectories.get(),
                                snapshots.get(), sets.get(),   estimates.get()};
    if (world) w.push_back(world.get());
    return w;
  }
};

StudyWriter::StudyWriter(std::string dir, const StudyOptions& options)
    : dir_(std::move(dir)), options_(options), curves_(options) {}
StudyWriter::~StudyWriter() = default;

bool StudyWriter::open(std::string* why) {
  std::error_code ec;
  fs::create_directories(fs::path(dir_) / "trials", ec);
  if (ec) {
    if (why) *why = dir_ + ": cannot create the output folder (" + ec.message() + ")";
    return false;
  }
  Files files{dir_, why};
  auto f = std::make_unique<RawFiles>();
  f->methods = files.open("trials/methods.csv", {"trial", "method", "fusion", "distance_m",
                                                 "final_error_m", "out_of_view", "min_g",
                                                 "max_step_m", "seconds", "empty_set_recoveries"});
  f->errors =
      files.open("trials/errors.csv", {"trial", "method", "fusion", "grid_index", "error_m"});
  f->targets = files.open("trials/targets.csv", {"trial", "target", "x", "y"});
  f->trajectories =
      files.open("trajectories.csv", {"trial", "method", "fusion", "k", "x", "y", "theta"});
  f->snapshots = files.open("snapshots.csv", {"trial", "method", "fusion", "k", "target", "est_x",
                                              "est_y", "cov_xx", "cov_xy", "cov_yy"});
  f->sets = files.open("snapshot_sets.csv",
                       {"trial", "method", "fusion", "k", "target", "vertex", "x", "y"});
  f->estimates =
      files.open("estimates.csv", {"trial", "method", "fusion", "checkpoint", "distance_m",
                                   "target", "true_x", "true_y", "est_x", "est_y", "cov_xx",
                                   "cov_xy", "cov_yy", "area_m2", "contains_truth"});
  for (csv::Writer* w : f->all())
    if (!w) return false;
  if (!options_.world.isIdeal()) {
    f->world =
        files.open("trials/world.csv", {"trial", "true_baseline_m", "true_focal_px", "true_cx",
                                        "true_cy", "right_pitch_rad", "right_yaw_rad", "k1",
                                        "scale_drift", "heading_drift_deg_per_m"});
    if (!f->world) return false;
  }
  files_ = std::move(f);
  return true;
}

bool StudyWriter::add(const TrialResult& t) {
  if (!files_ || !error_.empty()) return false;
  writeTargetRows(t, files_->targets.get());
  writeMethodRows(t, files_->methods.get());
  writeErrorRows(t, files_->errors.get());
  writeTrajectoryRows(t, files_->trajectories.get());
  writeSnapshotRows(t, files_->snapshots.get(), files_->sets.get());
  writeEstimateRows(t, files_->estimates.get());
  if (files_->world) writeWorldRow(options_, t.trial, files_->world.get());
  curves_.add(t);
  if (t.trial == 0) first_ = std::make_unique<TrialResult>(t);  // the figures' trial
  // A full disk is found within a few hundred trials, not after all of them.
  if (curves_.trials() % 256 == 0)
    for (csv::Writer* w : files_->all())
      if (!w->flush(&error_)) return false;
  return true;
}

bool StudyWriter::finish(const StudyOptions& o, double wall_seconds, bool stopped_early,
                         std::string* why) {
  if (!files_) {
    if (why) *why = dir_ + ": the study's files were not opened";
    return false;
  }
  if (!error_.empty()) {
    if (why) *why = error_;
    return false;
  }
  for (csv::Writer* w : files_->all())
    if (!w->commit(why)) return false;
  json params = parametersJson(o);
  params["wall_seconds"] = wall_seconds;
  if (!writeFileAtomic((fs::path(dir_) / "trials" / "study.json").string(),
                       params.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                       why))
    return false;
  return writeReports(dir_, o, curves_.trials(), first_.get(), curves_.curves(), wall_seconds, why,
                      stopped_early);
}

std::vector<MethodCurve> StudyWriter::curves() const {
  return curves_.curves();
}

bool writeStudy(const std::string& dir, const StudyOptions& o,
                const std::vector<TrialResult>& results, double wall_seconds, std::string* why,
                bool stopped_early) {
  StudyWriter writer(dir, o);
  if (!writer.open(why)) return false;
  for (const TrialResult& t : results)
    if (!writer.add(t)) break;
  return writer.finish(o, wall_seconds, stopped_early, why);
}

int jsonInt(const json& p, const char* key) {
  const json& v = p.at(key);
  if (v.is_number_integer() && v.get<long long>() >= std::numeric_limits<int>::min() &&
      v.get<long long>() <= std::numeric_limits<int>::max() &&
      !(v.is_number_unsigned() && v.get<unsigned long long>() > std::numeric_limits<int>::max()))
    return v.get<int>();
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d == std::floor(d) && d >= std::numeric_limits<int>::min() &&
        d <= std::numeric_limits<int>::max())
      return static_cast<int>(d);
  }
  throw std::runtime_error(std::string("'") + key + "' must be an integer in [" +
                           std::to_string(std::numeric_limits<int>::min()) + ", " +
                           std::to_string(std::numeric_limits<int>::max()) + "], got " +
                           v.dump(-1, ' ', false, json::error_handler_t::replace));
}

double jsonNumber(const json& p, const char* key) {
  const json& v = p.at(key);
  if (!v.is_number())
    throw std::runtime_error(std::string("'") + key + "' must be a number, got " +
                             v.dump(-1, ' ', false, json::error_handler_t::replace));
  return v.get<double>();
}

bool readStudyJson(const std::string& path, std::uintmax_t max_bytes, const std::string& what,
                   json* out, std::string* why) {
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec || !fs::is_regular_file(path)) {
    if (why) *why = path + ": cannot open";
    return false;
  }
  if (size > max_bytes) {
    if (why)
      *why =
          path + ": too large for " + what + " (over " + std::to_string(max_bytes >> 20) + " MiB)";
    return false;
  }
  std::ifstream in(path);
  if (!in) {
    if (why) *why = path + ": cannot open";
    return false;
  }
  try {
    in >> *out;
  } catch (const std::exception& e) {
    if (why) *why = path + ": corrupt JSON: " + e.what();
    return false;
  }
  return true;
}

namespace {

/// Reads one CSV of a slice, calling row(fields, reader, csvrow) for each data row.
template <typename F>
bool readRows(const std::string& path, std::size_t columns, std::string* why, F&& on_row) {
  auto r = csv::Reader::open(path, why);
  if (!r) return false;
  csv::Row row;
  if (!r->next(&row)) return true;  // header only or empty
  while (r->next(&row)) {
    if (row.fields.size() != columns) {
      if (why)
        *why = path + ":" + std::to_string(row.line) + ": expected " + std::to_string(columns) +
               " fields, got " + std::to_string(row.fields.size());
      return false;
    }
    if (!on_row(*r, row)) return false;
  }
  // A last row cut short (no newline) is dropped by the reader: a slice missing data.
  if (!r->truncation().empty()) {
    if (why) *why = r->truncation();
    return false;
  }
  return true;
}

/// The trials of one slice, read back from its CSV files (the columns writeRawFiles writes).
class SliceReader {
 public:
  SliceReader(const StudyOptions& o, std::string* why)
      : methods_(o.methods),
        fusions_(o.fusions),
        first_(o.first_trial),
        count_(o.trials),
        targets_(o.targets),
        why_(why) {}

  /// Reads every raw file of the slice in `dir`; false with *why naming the file and line, or
  /// the (trial, method, fusion) rows or targets a file lacks.
  bool read(const std::string& dir) {
    const fs::path tdir = fs::path(dir) / "trials";
    const fs::path top(dir);
    return rows(tdir / "targets.csv", 4, &SliceReader::targetRow) &&
           complete((tdir / "targets.csv").string(), (tdir / "methods.csv").string(), false) &&
           rows(tdir / "methods.csv", 10, &SliceReader::methodRow) &&
           complete((tdir / "targets.csv").string(), (tdir / "methods.csv").string(), true) &&
           rows(tdir / "errors.csv", 5, &SliceReader::errorRow) &&
           rows(top / "trajectories.csv", 7, &SliceReader::trajectoryRow) &&
           rows(top / "snapshots.csv", 10, &SliceReader::snapshotRow) &&
           rows(top / "snapshot_sets.csv", 8, &SliceReader::snapshotSetRow) &&
           rows(top / "estimates.csv", 15, &SliceReader::estimateRow) && whole(dir);
  }

  std::map<int, TrialResult>& trials() { return trials_; }

 private:
  using RowFn = bool (SliceReader::*)(const csv::Reader&, const csv::Row&);

  bool rows(const fs::path& path, std::size_t columns, RowFn on_row) {
    return readRows(path.string(), columns, why_, [&](const csv::Reader& r, const csv::Row& row) {
      return (this->*on_row)(r, row);
    });
  }

  bool num(const csv::Reader& r, const csv::Row& row, std::size_t c, double* v) {
    return csv::parseDouble(row.fields[c], r.at(row, c), v, why_);
  }
  bool integer(const csv::Reader& r, const csv::Row& row, std::size_t c, int* v) {
    return csv::parseInt(row.fields[c], r.at(row, c), v, why_);
  }
  bool fail(const std::string& what) {
    if (why_) *why_ = what;
    return false;
  }

  /// The (fusion, method) row of TrialResult::methods named by columns 1 and 2.
  int methodIndex(const csv::Reader& r, const csv::Row& row) {
    const std::size_t nm = methods_.size();
    for (std::size_t f = 0; f < fusions_.size(); ++f)
      if (row.fields[2] == toString(fusions_[f]))
        for (std::size_t i = 0; i < nm; ++i)
          if (row.fields[1] == toString(methods_[i])) return static_cast<int>(f * nm + i);
    fail(r.at(row, 1).str() + ": unknown method/fusion '" + row.fields[1] + "/" + row.fields[2] +
         "'");
    return -1;
  }

  /// Every trial of the slice's range (study.json) has its `targets` targets (targets.csv)
  /// and, when `methods`, its row of every (method, fusion) (methods.csv).
  bool complete(const std::string& targets_csv, const std::string& methods_csv, bool methods) {
    const std::size_t nm = methods_.size();
    for (int t = first_; t < first_ + count_; ++t) {
      const auto it = trials_.find(t);
      const int have = it == trials_.end() ? 0 : targets_seen_[t];
      if (have != targets_)
        return fail(targets_csv + ": trial " + std::to_string(t) + " has " + std::to_string(have) +
                    " of its " + std::to_string(targets_) +
                    " targets (a slice cut short or edited?)");
      if (!methods) continue;
      for (std::size_t i = 0; i < it->second.methods.size(); ++i)
        if (!methods_seen_.count({t, static_cast<int>(i)}))
          return fail(methods_csv + ": no row for trial " + std::to_string(t) + ", " +
                      toString(methods_[i % nm]) + " with " + toString(fusions_[i / nm]) +
                      " (a slice cut short or edited?)");
    }
    return true;
  }

  bool trialInRange(const csv::Reader& r, const csv::Row& row, int t) {
    if (t >= first_ && t - first_ < count_) return true;
    return fail(r.at(row, 0).str() + ": trial " + std::to_string(t) +
                " is outside the slice's trials " + std::to_string(first_) + ".." +
                std::to_string(first_ + count_ - 1) + " (study.json)");
  }
  bool targetInRange(const csv::Reader& r, const csv::Row& row, std::size_t c, int i) {
    if (i >= 0 && i < targets_) return true;
    return fail(r.at(row, c).str() + ": target index " + std::to_string(i) + " is outside 0.." +
                std::to_string(targets_ - 1) + " (the study has " + std::to_string(targets_) +
                " targets)");
  }

  TrialResult& trialOf(int t) {
    const std::size_t nm = methods_.size();
    TrialResult& r = trials_[t];
    r.trial = t;
    r.methods.resize(fusions_.size() * nm);
    for (std::size_t i = 0; i < r.methods.size(); ++i) {
      r.methods[i].method = methods_[i % nm];
      r.methods[i].fusion = fusions_[i / nm];
    }
    return r;
  }

  /// The (trial, method, fusion) of columns 0..2.
  MethodTrial* rowOf(const csv::Reader& r, const csv::Row& row) {
    int t;
    if (!integer(r, row, 0, &t) || !trialInRange(r, row, t)) return nullptr;
    const auto it = trials_.find(t);
    if (it == trials_.end()) {
      fail(r.at(row, 0).str() + ": trial " + std::to_string(t) + " has no targets in targets.csv");
      return nullptr;
    }
    const int m = methodIndex(r, row);
    last_trial_ = t;
    last_method_ = m;
    return m < 0 ? nullptr : &it->second.methods[m];
  }

  bool targetRow(const csv::Reader& r, const csv::Row& row) {
    int t, i;
    double x, y;
    if (!integer(r, row, 0, &t) || !integer(r, row, 1, &i) || !num(r, row, 2, &x) ||
        !num(r, row, 3, &y) || !trialInRange(r, row, t) || !targetInRange(r, row, 1, i))
      return false;
    auto& tg = trialOf(t).targets;
    if (static_cast<int>(tg.size()) <= i) tg.resize(static_cast<std::size_t>(i) + 1);
    if (!seen_target_.insert({t, i}).second)
      return fail(r.at(row, 1).str() + ": target " + std::to_string(i) + " of trial " +
                  std::to_string(t) + " given twice");
    ++targets_seen_[t];
    tg[i] = Vec2(x, y);
    return true;
  }

  bool methodRow(const csv::Reader& r, const csv::Row& row) {
    MethodTrial* mt = rowOf(r, row);
    std::int64_t oov;
    if (mt && !methods_seen_.insert({last_trial_, last_method_}).second)
      return fail(r.at(row, 0).str() + ": the row of trial " + row.fields[0] + ", " +
                  row.fields[1] + " with " + row.fields[2] + " is given twice");
    if (!mt || !num(r, row, 3, &mt->distance_m) || !num(r, row, 4, &mt->final_error_m) ||
        !csv::parseInt64(row.fields[5], r.at(row, 5), &oov, why_))
      return false;
    mt->out_of_view = static_cast<long>(oov);
    return num(r, row, 6, &mt->min_g) && num(r, row, 7, &mt->max_step_m) &&
           num(r, row, 8, &mt->seconds) && integer(r, row, 9, &mt->empty_recoveries);
  }

  bool errorRow(const csv::Reader& r, const csv::Row& row) {
    MethodTrial* mt = rowOf(r, row);
    int j;
    double e;
    if (!mt || !integer(r, row, 3, &j) || !num(r, row, 4, &e)) return false;
    if (static_cast<int>(mt->error_on_grid.size()) != j)
      return fail(r.at(row, 3).str() + ": grid index out of order");
    mt->error_on_grid.push_back(e);
    return true;
  }

  bool trajectoryRow(const csv::Reader& r, const csv::Row& row) {
    MethodTrial* mt = rowOf(r, row);
    int k;
    Pose2 pose;
    if (!mt || !integer(r, row, 3, &k) || !num(r, row, 4, &pose.r.x()) ||
        !num(r, row, 5, &pose.r.y()) || !num(r, row, 6, &pose.theta))
      return false;
    mt->trajectory.push_back(pose);
    return true;
  }

  bool snapshotRow(const csv::Reader& r, const csv::Row& row) {
    MethodTrial* mt = rowOf(r, row);
    int k, i;
    TargetEstimate e;
    double xy;
    if (!mt || !integer(r, row, 3, &k) || !integer(r, row, 4, &i) || !num(r, row, 5, &e.mean.x()) ||
        !num(r, row, 6, &e.mean.y()) || !num(r, row, 7, &e.cov(0, 0)) || !num(r, row, 8, &xy) ||
        !num(r, row, 9, &e.cov(1, 1)))
      return false;
    if (!targetInRange(r, row, 4, i)) return false;
    e.cov(0, 1) = e.cov(1, 0) = xy;
    auto& snaps = mt->snapshots;
    if (snaps.empty() || snaps.back().first != k)
      snaps.emplace_back(k, std::vector<TargetEstimate>{});
    auto& est = snaps.back().second;
    if (static_cast<int>(est.size()) != i) return outOfOrder(r, row, 4, i, est.size());
    est.push_back(e);
    return true;
  }

  bool snapshotSetRow(const csv::Reader& r, const csv::Row& row) {
    MethodTrial* mt = rowOf(r, row);
    int k, i, v;
    Vec2 x;
    if (!mt || !integer(r, row, 3, &k) || !integer(r, row, 4, &i) || !integer(r, row, 5, &v) ||
        !num(r, row, 6, &x.x()) || !num(r, row, 7, &x.y()))
      return false;
    // Snapshot s is the one whose k this is (snapshots.csv was read first).
    std::size_t s = 0;
    while (s < mt->snapshots.size() && mt->snapshots[s].first != k) ++s;
    if (s == mt->snapshots.size() || i < 0 || v < 0)
      return fail(r.at(row, 3).str() + ": no such snapshot or target");
    if (!targetInRange(r, row, 4, i)) return false;
    auto& sets = mt->snapshot_sets;
    if (sets.size() < mt->snapshots.size()) sets.resize(mt->snapshots.size());
    if (static_cast<int>(sets[s].size()) <= i) sets[s].resize(i + 1);
    sets[s][i].push_back(x);
    return true;
  }

  bool estimateRow(const csv::Reader& r, const csv::Row& row) {
    MethodTrial* mt = rowOf(r, row);
    double d, xy, area = std::numeric_limits<double>::quiet_NaN();
    int i, contains = -1;
    TargetEstimate e;
    if (!mt || !num(r, row, 4, &d) || !integer(r, row, 5, &i) || !num(r, row, 8, &e.mean.x()) ||
        !num(r, row, 9, &e.mean.y()) || !num(r, row, 10, &e.cov(0, 0)) || !num(r, row, 11, &xy) ||
        !num(r, row, 12, &e.cov(1, 1)))
      return false;
    if (!row.fields[13].empty() && (!num(r, row, 13, &area) || !integer(r, row, 14, &contains)))
      return false;
    e.cov(0, 1) = e.cov(1, 0) = xy;
    auto& cps = mt->checkpoints;
    if (cps.empty() || cps.back().label != row.fields[3]) {
      cps.emplace_back();
      cps.back().label = row.fields[3];
      cps.back().distance_m = d;
    }
    CheckpointEstimates& c = cps.back();
    if (!targetInRange(r, row, 5, i)) return false;
    if (static_cast<int>(c.targets.size()) != i) return outOfOrder(r, row, 5, i, c.targets.size());
    c.targets.push_back(e);
    c.area_m2.push_back(area);
    c.contains_truth.push_back(contains);
    return true;
  }

  /// A snapshot (snapshots.csv) and a checkpoint (estimates.csv) list every target, 0..targets-1
  /// in order; a set (snapshot_sets.csv) may leave a target out (an empty set has no vertex).
  bool whole(const std::string& dir) {
    const auto short_of = [&](const std::string& file, int t, const MethodTrial& m,
                              const std::string& at, std::size_t n) {
      return fail((fs::path(dir) / file).string() + ": trial " + std::to_string(t) + ", " +
                  toString(m.method) + " with " + toString(m.fusion) + " at " + at + " has " +
                  std::to_string(n) + " of its " + std::to_string(targets_) +
                  " targets (a slice cut short or edited?)");
    };
    const auto n_targets = static_cast<std::size_t>(targets_);
    for (auto& [t, trial] : trials_)
      for (MethodTrial& m : trial.methods) {
        for (const auto& [k, est] : m.snapshots)
          if (est.size() != n_targets)
            return short_of("snapshots.csv", t, m, "k " + std::to_string(k), est.size());
        for (const CheckpointEstimates& c : m.checkpoints)
          if (c.targets.size() != n_targets)
            return short_of("estimates.csv", t, m, c.label, c.targets.size());
        for (auto& set : m.snapshot_sets) set.resize(n_targets);
      }
    return true;
  }

  bool outOfOrder(const csv::Reader& r, const csv::Row& row, std::size_t c, int i,
                  std::size_t expected) {
    return fail(r.at(row, c).str() + ": target " + std::to_string(i) + " where target " +
                std::to_string(expected) + " comes next (targets are listed 0.." +
                std::to_string(targets_ - 1) + " in order)");
  }

  const std::vector<Method> methods_;
  const std::vector<Fusion> fusions_;
  const int first_, count_, targets_;
  std::string* why_;
  std::map<int, TrialResult> trials_;
  std::map<int, int> targets_seen_;
  std::set<std::pair<int, int>> seen_target_, methods_seen_;
  int last_trial_ = -1, last_method_ = -1;  ///< of the last rowOf
};

/// Reads the parameters of the slice in `dir` (trials/study.json): the first slice's become
/// *merged and *reference (the parameters a slice's own trial range aside); a later slice's must
/// equal *reference. Adds the slice's wall time to *wall.
bool readSliceParameters(const std::string& dir, const std::string& first_dir, json* reference,
                         StudyOptions* merged, double* wall, std::string* why) {
  const std::string meta = (fs::path(dir) / "trials" / "study.json").string();
  json p;
  if (!readStudyJson(meta, 1u << 20, "a study's parameters", &p, why)) {
    if (why && why->find("cannot open") != std::string::npos)
      *why = meta + ": cannot open; " + kNotAStudyFolder;
    return false;
  }
  if (!p.is_object()) {
    if (why) *why = meta + ": not a JSON object; " + kNotAStudyFolder;
    return false;
  }
  // The build that wrote the slice: planners and fusions change between versions.
  const std::string version = p.contains("nbv_version") && p["nbv_version"].is_string()
                                  ? p["nbv_version"].get<std::string>()
                                  : "";
  if (version != NBV_VERSION) {
    if (why)
      *why =
          meta + ": written by " +
          (version.empty() ? std::string("an nbv without a version key (before 0.1.0's merge key)")
                           : "nbv " + version) +
          ", this is nbv " + NBV_VERSION + "; merge only slices of one build (run them again)";
    return false;
  }
  // The slice's own trials, checked as on the command line before anything is allocated.
  StudyOptions slice;
  if (!optionsFromJson(p, &slice, why) || !slice.isValid(why) ||
      !checkPlausibleRig(slice.planner.rig, why)) {
    if (why) *why = meta + ": " + *why;
    return false;
  }
  const double slice_wall = p.contains("wall_seconds") && p["wall_seconds"].is_number()
                                ? p["wall_seconds"].get<double>()
                            : p.contains("wall_seconds") ? -1.0
                                                         : 0.0;
  if (!std::isfinite(slice_wall) || slice_wall < 0.0) {
    if (why) *why = meta + ": wall_seconds must be finite and >= 0";
    return false;
  }
  *wall += slice_wall;
  json key = p;
  for (const char* k : {"trials", "first_trial", "wall_seconds"}) key.erase(k);
  if (reference->is_null()) {
    *reference = key;
    *merged = slice;
  } else if (key != *reference) {
    if (why) *why = meta + ": parameters differ from those of " + first_dir;
    return false;
  }
  merged->first_trial = slice.first_trial;
  merged->trials = slice.trials;
  return true;
}

}  // namespace

bool mergeStudies(const std::vector<std::string>& dirs, const std::string& out_dir,
                  std::string* why) {
  if (dirs.empty()) {
    if (why) *why = "no study folder to merge";
    return false;
  }
  StudyOptions merged;
  json reference;
  double wall = 0.0;
  std::map<int, TrialResult> trials;
  long long total_trials = 0;
  for (const std::string& dir : dirs) {
    if (!readSliceParameters(dir, dirs.front(), &reference, &merged, &wall, why)) return false;
    total_trials += merged.trials;
    if (merged.estimatedBytes(static_cast<int>(std::min<long long>(total_trials, 1LL << 30))) >
        kMaxStudyBytes) {
      if (why)
        *why = dir + ": the merged study would hold " + std::to_string(total_trials) +
               " trials in memory, more than nbv's limit of " +
               std::to_string(static_cast<long long>(kMaxStudyBytes / 1e6)) +
               " MB (merge fewer slices)";
      return false;
    }
    SliceReader slice(merged, why);
    if (!slice.read(dir)) return false;
    for (auto& [t, r] : slice.trials()) {
      if (trials.count(t)) {
        if (why) *why = dir + ": trial " + std::to_string(t) + " is also in another folder";
        return false;
      }
      trials.emplace(t, std::move(r));
    }
  }
  // The merged study claims trials first..last: each of them must be in one of the folders.
  std::string missing;
  int expected = trials.empty() ? 0 : trials.begin()->first;
  for (const auto& entry : trials) {
    const int t = entry.first;
    if (t > expected)
      missing += (missing.empty() ? "" : ", ") + std::to_string(expected) +
                 (t - 1 > expected ? ".." + std::to_string(t - 1) : "");
    expected = t + 1;
  }
  if (!missing.empty()) {
    if (why)
      *why = "the slices leave a gap: trial(s) " + missing +
             " are in none of the folders (run them with --first-trial and merge that folder "
             "too)";
    return false;
  }
  std::vector<TrialResult> sorted;
  for (auto& [t, r] : trials) sorted.push_back(std::move(r));
  merged.trials = static_cast<int>(sorted.size());
  merged.first_trial = sorted.empty() ? 0 : sorted.front().trial;
  return writeStudy(out_dir, merged, sorted, wall, why);
}

}  // namespace nbv
