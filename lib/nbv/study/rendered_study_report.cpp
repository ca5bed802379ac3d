#include "nbv/study/rendered_study_report.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <opencv2/core.hpp>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/scene/scene.hpp"
#include "nbv/study/point_study_report.hpp"
#include "nbv/viz/draw.hpp"
#include "nbv/viz/plot.hpp"
#include "nbv/viz/png.hpp"

namespace nbv {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kGridM = 1e-3;  ///< the distance grid of error_vs_distance.csv

/// What the files need from the parameters: the runs of a scene and the number of frames.
struct Shape {
  std::vector<Method> methods;
  std::vector<Fusion> fusions;
  int steps = 0, targets = 0;
  bool bundle = false;  ///< study --bundle: raw/bundle.csv, bundle.csv, ...
};

bool shapeOf(const json& p, Shape* s, std::string* why) {
  try {
    s->methods.clear();
    s->fusions.clear();
    for (const auto& m : p.at("methods")) s->methods.push_back(parseMethod(m).value());
    for (const auto& f : p.at("fusions")) s->fusions.push_back(parseFusion(f).value());
    s->steps = jsonInt(p, "steps");
    s->targets = jsonInt(p, "targets");
    s->bundle = p.contains("bundle");
    return true;
  } catch (const std::exception& e) {
    if (why) *why = std::string("bad study parameters: ") + e.what();
    return false;
  }
}

json number(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

/// Linear interpolation between order statistics (type 7) of sorted values.
double quantile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return kNaN;
  const double h = p * static_cast<double>(sorted.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

/// Accumulates the targets of several scenes at one frame or distance.
class StatsBuilder {
 public:
  void add(const std::vector<double>& errors, const std::vector<double>& nees) {
    bool any = false;
    for (std::size_t i = 0; i < errors.size(); ++i) {
      if (!std::isfinite(errors[i])) continue;
      any = true;
      err_.push_back(errors[i]);
      if (i < nees.size() && std::isfinite(nees[i])) nees_.push_back(nees[i]);
    }
    scenes_ += any ? 1 : 0;
  }
  ErrorStats finish() {
    ErrorStats s;
    s.targets = static_cast<int>(err_.size());
    s.scenes = scenes_;
    std::sort(err_.begin(), err_.end());
    s.mean = err_.empty() ? kNaN : sum(err_) / static_cast<double>(err_.size());
    s.median = quantile(err_, 0.5);
    s.q1 = quantile(err_, 0.25);
    s.q3 = quantile(err_, 0.75);
    s.mean_nees = nees_.empty() ? kNaN : sum(nees_) / static_cast<double>(nees_.size());
    s.frac_inside = nees_.empty()
                        ? kNaN
                        : static_cast<double>(std::count_if(
                              nees_.begin(), nees_.end(), [](double q) { return q <= kNees95; })) /
                              static_cast<double>(nees_.size());
    return s;
  }

 private:
  static double sum(const std::vector<double>& v) {
    double t = 0;
    for (double x : v) t += x;  // in order: the same sum for the same data
    return t;
  }
  std::vector<double> err_, nees_;
  int scenes_ = 0;
};

/// The first frame whose distance traveled is at least d (-1: the run never got that far).
int frameAtDistance(const RenderedRun& r, double d) {
  const auto it = std::lower_bound(r.distance_m.begin(), r.distance_m.end(), d - 1e-12);
  return it == r.distance_m.end() ? -1 : static_cast<int>(it - r.distance_m.begin());
}

/// Grid points a run reached: 0 .. floor(total / grid).
int gridPoints(const RenderedRun& r) {
  return r.distance_m.empty()
             ? 0
             : static_cast<int>(std::floor(r.distance_m.back() / kGridM + 1e-9)) + 1;
}

/// One (fusion, method): the statistics after every frame and on the distance grid.
struct Curve {
  Method method = Method::Supremum;
  Fusion fusion = Fusion::Kalman;
  std::vector<ErrorStats> frames, distance;
  double mean_distance_m = 0;
};

std::vector<Curve> curvesOf(const Shape& sh, const std::vector<RenderedScene>& scenes) {
  const std::size_t nm = sh.methods.size();
  std::vector<Curve> curves(sh.fusions.size() * nm);
  for (std::size_t c = 0; c < curves.size(); ++c) {
    Curve& cv = curves[c];
    cv.method = sh.methods[c % nm];
    cv.fusion = sh.fusions[c / nm];
    for (int k = 0; k < sh.steps; ++k) {
      StatsBuilder b;
      for (const RenderedScene& s : scenes) {
        const RenderedRun& r = s.runs.at(c);
        if (k < static_cast<int>(r.error_m.size())) b.add(r.error_m[k], r.nees[k]);
      }
      cv.frames.push_back(b.finish());
    }
    int points = 0;
    for (const RenderedScene& s : scenes) {
      points = std::max(points, gridPoints(s.runs.at(c)));
      cv.mean_distance_m += s.runs.at(c).distance_m.empty() ? 0.0 : s.runs.at(c).distance_m.back();
    }
    if (!scenes.empty()) cv.mean_distance_m /= static_cast<double>(scenes.size());
    for (int j = 0; j < points; ++j) {
      StatsBuilder b;
      for (const RenderedScene& s : scenes) {
        const RenderedRun& r = s.runs.at(c);
        const int k = j < gridPoints(r) ? frameAtDistance(r, j * kGridM) : -1;
        if (k >= 0) b.add(r.error_m[k], r.nees[k]);
      }
      cv.distance.push_back(b.finish());
    }
  }
  return curves;
}

std::string distanceLabel(double d) {
  return csv::formatDouble(d);
}

json statsJson(const ErrorStats& s) {
  return {{"targets", s.targets},
          {"scenes", s.scenes},
          {"mean_error_m", number(s.mean)},
          {"median_error_m", number(s.median)},
          {"q1_error_m", number(s.q1)},
          {"q3_error_m", number(s.q3)},
          {"mean_nees", number(s.mean_nees)},
          {"frac_inside_95", number(s.frac_inside)}};
}

ErrorStats atDistance(const Curve& c, double d) {
  const auto j = static_cast<std::size_t>(std::lround(d / kGridM));
  return j < c.distance.size() ? c.distance[j] : StatsBuilder().finish();
}

// -- the aggregated tables --------------------------------------------------------------------

void statsFields(const ErrorStats& s, csv::Writer* w) {
  w->field(s.targets);
  for (double v : {s.mean, s.median, s.q1, s.q3, s.mean_nees, s.frac_inside})
    if (std::isfinite(v))
      w->field(v);
    else
      w->empty();
}

const std::vector<std::string> kStatsHeader{"targets",       "mean_error_m", "median_error_m",
                                            "q1_error_m",    "q3_error_m",   "mean_nees",
                                            "frac_inside_95"};

std::vector<std::string> header(std::vector<std::string> first, bool with_scenes) {
  if (with_scenes) first.push_back("scenes");
  first.insert(first.end(), kStatsHeader.begin(), kStatsHeader.end());
  return first;
}

bool writeCurves(const std::string& dir, const std::vector<Curve>& curves, std::string* why) {
  auto wf = csv::Writer::createAtomic((fs::path(dir) / "error_vs_frames.csv").string(), why);
  auto wd = csv::Writer::createAtomic((fs::path(dir) / "error_vs_distance.csv").string(), why);
  if (!wf || !wd) return false;
  wf->row(header({"method", "fusion", "frame"}, true));
  wd->row(header({"method", "fusion", "distance_m"}, true));
  for (const Curve& c : curves) {
    for (std::size_t k = 0; k < c.frames.size(); ++k) {
      wf->field(toString(c.method)).field(toString(c.fusion)).field(static_cast<int>(k + 1));
      wf->field(c.frames[k].scenes);
      statsFields(c.frames[k], wf.get());
      wf->endRow();
    }
    for (std::size_t j = 0; j < c.distance.size(); ++j) {
      wd->field(toString(c.method))
          .field(toString(c.fusion))
          .field(static_cast<double>(j) * kGridM);
      wd->field(c.distance[j].scenes);
      statsFields(c.distance[j], wd.get());
      wd->endRow();
    }
  }
  return wf->commit(why) && wd->commit(why);
}

/// Mean over a scene's estimated tags of values[k] (NaN without any).
double meanAt(const std::vector<std::vector<double>>& values, int k) {
  if (k < 0 || k >= static_cast<int>(values.size())) return kNaN;
  double s = 0;
  int n = 0;
  for (double v : values[k])
    if (std::isfinite(v)) {
      s += v;
      ++n;
    }
  return n ? s / n : kNaN;
}

bool writePerScene(const std::string& dir, const Shape& sh,
                   const std::vector<RenderedScene>& scenes, std::string* why) {
  auto w = csv::Writer::createAtomic((fs::path(dir) / "per_scene.csv").string(), why);
  if (!w) return false;
  std::vector<std::string> head{"scene",
                                "method",
                                "fusion",
                                "frames",
                                "distance_m",
                                "baseline_step_m",
                                "frames_with_detections",
                                "final_mean_error_m",
                                "final_mean_nees",
                                "final_frac_inside_95"};
  const std::vector<int> fc = renderedFrameCheckpoints(sh.steps);
  for (int f : fc) head.push_back("mean_error_m_at_frame_" + std::to_string(f));
  for (double d : renderedDistanceCheckpoints())
    head.push_back("mean_error_m_at_" + distanceLabel(d) + "m");
  w->row(head);
  auto opt = [&](double v) {
    if (std::isfinite(v))
      w->field(v);
    else
      w->empty();
  };
  for (const RenderedScene& s : scenes)
    for (const RenderedRun& r : s.runs) {
      const int last = static_cast<int>(r.poses.size()) - 1;
      w->field(s.scene).field(toString(r.method)).field(toString(r.fusion));
      w->field(static_cast<int>(r.poses.size()));
      opt(last >= 0 ? r.distance_m[last] : kNaN);
      w->field(r.baseline_step_m).field(r.frames_with_detections);
      opt(meanAt(r.error_m, last));
      opt(meanAt(r.nees, last));
      double inside = kNaN;
      if (last >= 0) {
        int n = 0, in = 0;
        for (double q : r.nees[last])
          if (std::isfinite(q)) {
            ++n;
            in += q <= kNees95 ? 1 : 0;
          }
        if (n) inside = static_cast<double>(in) / n;
      }
      opt(inside);
      for (int f : fc) opt(meanAt(r.error_m, f - 1));
      for (double d : renderedDistanceCheckpoints()) opt(meanAt(r.error_m, frameAtDistance(r, d)));
      w->endRow();
    }
  return w->commit(why);
}

json summaryJson(const json& params, const Shape& sh, const std::vector<Curve>& curves,
                 std::size_t scenes_run, bool stopped_early) {
  json fusions = json::object();
  const std::vector<int> fc = renderedFrameCheckpoints(sh.steps);
  const std::size_t nm = sh.methods.size();
  for (std::size_t c = 0; c < curves.size(); ++c) {
    const Curve& cv = curves[c];
    json e;
    e["mean_distance_m"] = number(cv.mean_distance_m);
    json frames = json::object(), dist = json::object();
    for (int f : fc) frames[std::to_string(f)] = statsJson(cv.frames.at(f - 1));
    for (double d : renderedDistanceCheckpoints())
      dist[distanceLabel(d)] = statsJson(atDistance(cv, d));
    e["at_frames"] = frames;
    e["at_distance_m"] = dist;
    // The gradient methods against the better baseline with the same fusion (mean errors).
    if (objectiveOf(cv.method)) {
      const std::size_t first = c - c % nm;
      json rf = json::object(), rd = json::object();
      auto best = [&](auto stat_of) {
        double b = kNaN;
        for (std::size_t m = 0; m < nm; ++m)
          if (sh.methods[m] == Method::Circle || sh.methods[m] == Method::Straight) {
            const double v = stat_of(curves[first + m]).mean;
            if (std::isfinite(v) && !(v >= b)) b = v;
          }
        return b;
      };
      for (int f : fc) {
        const double b = best([&](const Curve& o) { return o.frames.at(f - 1); });
        rf[std::to_string(f)] = number(cv.frames.at(f - 1).mean / b);
      }
      for (double d : renderedDistanceCheckpoints()) {
        const double b = best([&](const Curve& o) { return atDistance(o, d); });
        rd[distanceLabel(d)] = number(atDistance(cv, d).mean / b);
      }
      e["mean_error_over_best_baseline"] = {{"at_frames", rf}, {"at_distance_m", rd}};
    }
    fusions[toString(cv.fusion)][toString(cv.method)] = e;
  }
  return {{"parameters", params},
          {"scenes_run", scenes_run},
          {"stopped_early", stopped_early},
          {"checkpoints",
           {{"frames", fc}, {"distance_m", renderedDistanceCheckpoints()}, {"nees_95", kNees95}}},
          {"fusions", fusions}};
}

// -- study --bundle ---------------------------------------------------------------------------

/// The bundle's statistics of one (fusion, method) curve at frame checkpoint f over the scenes
/// (the runs that reached it); scenes without an estimate there count their tags as missing.
ErrorStats bundleStatsAt(const std::vector<RenderedScene>& scenes, std::size_t c, int f) {
  StatsBuilder b;
  for (const RenderedScene& s : scenes)
    for (const RenderedBundleCheckpoint& k : s.runs.at(c).bundle)
      if (k.frame == f && k.error.empty()) b.add(k.error_m, k.nees);
  return b.finish();
}

/// bundle.csv: per fusion, method and frame checkpoint the bundle-corrected statistics beside
/// the fused ones, and the mean sigmas of the rig correction's focal length and baseline.
bool writeBundleTable(const std::string& dir, const Shape& sh, const std::vector<Curve>& curves,
                      const std::vector<RenderedScene>& scenes, std::string* why) {
  auto w = csv::Writer::createAtomic((fs::path(dir) / "bundle.csv").string(), why);
  if (!w) return false;
  std::vector<std::string> head = header({"method", "fusion", "frame"}, true);
  for (const char* h : {"fused_mean_error_m", "fused_mean_nees", "fused_frac_inside_95",
                        "mean_focal_sd", "mean_baseline_sd"})
    head.push_back(h);
  w->row(head);
  for (std::size_t c = 0; c < curves.size(); ++c)
    for (int f : renderedFrameCheckpoints(sh.steps)) {
      const ErrorStats b = bundleStatsAt(scenes, c, f);
      const ErrorStats& fused = curves[c].frames.at(f - 1);
      double focal = 0, baseline = 0;
      int n = 0;
      for (const RenderedScene& s : scenes)
        for (const RenderedBundleCheckpoint& k : s.runs.at(c).bundle)
          if (k.frame == f && k.error.empty()) focal += k.focal_sd, baseline += k.baseline_sd, ++n;
      w->field(toString(curves[c].method));
      w->field(toString(curves[c].fusion));
      w->field(f);
      w->field(b.scenes);
      statsFields(b, w.get());
      for (double v : {fused.mean, fused.mean_nees, fused.frac_inside, n ? focal / n : kNaN,
                       n ? baseline / n : kNaN})
        if (std::isfinite(v))
          w->field(v);
        else
          w->empty();
      w->endRow();
    }
  return w->commit(why);
}

/// bundle_per_scene.csv: every run's bundle adjustment at each frame checkpoint.
bool writeBundlePerScene(const std::string& dir, const std::vector<RenderedScene>& scenes,
                         std::string* why) {
  auto w = csv::Writer::createAtomic((fs::path(dir) / "bundle_per_scene.csv").string(), why);
  if (!w) return false;
  w->row({"scene", "method", "fusion", "frame", "keyframes", "iterations", "rms_px", "mean_error_m",
          "mean_nees", "frac_inside_95", "focal_rel", "focal_sd", "baseline_rel", "baseline_sd",
          "scale_drift", "error"});
  for (const RenderedScene& s : scenes)
    for (const RenderedRun& r : s.runs)
      for (const RenderedBundleCheckpoint& k : r.bundle) {
        StatsBuilder b;
        b.add(k.error_m, k.nees);
        const ErrorStats st = b.finish();
        w->field(s.scene);
        w->field(toString(r.method));
        w->field(toString(r.fusion));
        w->field(k.frame);
        w->field(k.keyframes);
        w->field(k.iterations);
        for (double v : {k.rms_px, st.mean, st.mean_nees, st.frac_inside, k.focal_rel, k.focal_sd,
                         k.baseline_rel, k.baseline_sd, k.scale_drift})
          if (std::isfinite(v) && k.error.empty())
            w->field(v);
          else
            w->empty();
        w->field(k.error);
        w->endRow();
      }
  return w->commit(why);
}

/// summary.json's "bundle" of one (fusion, method): the statistics at the frame checkpoints and,
/// for a gradient method, its mean error over the better baseline's (both bundle-corrected).
json bundleSummary(const Shape& sh, const std::vector<RenderedScene>& scenes, std::size_t c) {
  const std::size_t nm = sh.methods.size();
  json frames = json::object(), ratio = json::object();
  for (int f : renderedFrameCheckpoints(sh.steps)) {
    const ErrorStats st = bundleStatsAt(scenes, c, f);
    frames[std::to_string(f)] = statsJson(st);
    if (objectiveOf(sh.methods[c % nm])) {
      double b = kNaN;
      for (std::size_t m = 0; m < nm; ++m)
        if (sh.methods[m] == Method::Circle || sh.methods[m] == Method::Straight) {
          const double v = bundleStatsAt(scenes, c - c % nm + m, f).mean;
          if (std::isfinite(v) && !(v >= b)) b = v;
        }
      ratio[std::to_string(f)] = number(st.mean / b);
    }
  }
  json e{{"at_frames", frames}};
  if (objectiveOf(sh.methods[c % nm])) e["mean_error_over_best_baseline"] = {{"at_frames", ratio}};
  return e;
}

// -- figures ----------------------------------------------------------------------------------

/// One panel per fusion, stacked: per method the median (solid) in its quartile band and the
/// mean (dashed) against frames or distance; the distance curves end where a scene's run ends.
bool writeFigure(const std::string& path, const Shape& sh, const std::vector<Curve>& curves,
                 std::size_t scenes_run, bool by_distance, std::string* why) {
  const std::size_t nm = sh.methods.size();
  std::vector<std::vector<viz::Series>> panel_series;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;  // over every panel [m]
  for (std::size_t f = 0; f < sh.fusions.size(); ++f) {
    std::vector<viz::Series> series;
    for (std::size_t m = 0; m < nm; ++m) {
      const Curve& c = curves[f * nm + m];
      const std::vector<ErrorStats>& st = by_distance ? c.distance : c.frames;
      viz::Series med{toString(c.method), {}, {}, methodColor(c.method)};
      viz::Series mean{"", {}, {}, methodColor(c.method), 1, true};
      for (std::size_t i = 0; i < st.size(); ++i) {
        if (by_distance && st[i].scenes < static_cast<int>(scenes_run)) break;
        const double x = by_distance ? static_cast<double>(i) * kGridM : static_cast<double>(i + 1);
        for (double v : {st[i].q1, st[i].q3, st[i].mean, st[i].median})
          if (v > 0.0 && std::isfinite(v)) {
            lo = std::min(lo, v);
            hi = std::max(hi, v);
          }
        med.x.push_back(x);
        med.y.push_back(st[i].median);
        med.band_low.push_back(st[i].q1);
        med.band_high.push_back(st[i].q3);
        mean.x.push_back(x);
        mean.y.push_back(st[i].mean);
      }
      series.push_back(std::move(med));
      series.push_back(std::move(mean));
    }
    series.push_back({"median, band: quartiles", {}, {}, viz::colors::kBlack});
    series.push_back({"mean", {}, {}, viz::colors::kBlack, 1, true});
    panel_series.push_back(std::move(series));
  }
  // One error axis for every panel (whole decades), so that the fusions compare at a glance.
  std::optional<double> y_min, y_max;
  if (hi > 0.0) {
    y_min = std::pow(10.0, std::floor(std::log10(1e3 * lo) + 1e-9));
    y_max = std::pow(10.0, std::ceil(std::log10(1e3 * hi) - 1e-9));
  }
  std::vector<cv::Mat> panels;
  for (std::size_t f = 0; f < sh.fusions.size(); ++f) {
    viz::PlotOptions po;
    po.y_min = y_min;
    po.y_max = y_max;
    po.title = std::string(toString(sh.fusions[f])) + " driving: target error vs " +
               (by_distance ? "distance" : "frames") + " (" + std::to_string(scenes_run) +
               " scenes x " + std::to_string(sh.targets) + " targets)";
    po.x_label = by_distance ? "distance traveled [cm]" : "frames";
    po.y_label = "error per target [mm], log scale";
    po.x_scale = by_distance ? 100.0 : 1.0;
    po.y_scale = 1000.0;
    po.x_min = 0.0;
    if (!by_distance) po.x_max = sh.steps;
    po.log_y = true;
    po.height = 520;
    panels.push_back(viz::linePlot(panel_series[f], po));
  }
  cv::Mat fig;
  cv::vconcat(panels, fig);
  int y = 0;
  for (const cv::Mat& p : panels) {
    viz::relocateText(p, fig, {0, y});
    y += p.rows;
  }
  return viz::writePng(path, fig, why);
}

// -- raw files --------------------------------------------------------------------------------

void optField(csv::Writer* w, double v) {
  if (std::isfinite(v))
    w->field(v);
  else
    w->empty();
}

/// The columns of raw/bundle.csv before each tag's error and NEES.
const std::vector<std::string> kRawBundleHeader{
    "scene",     "method",   "fusion",       "frame",       "keyframes",   "iterations", "rms_px",
    "focal_rel", "focal_sd", "baseline_rel", "baseline_sd", "scale_drift", "error"};

/// raw/bundle.csv (study --bundle): every run's bundle adjustment at each checkpoint, per tag.
bool writeRawBundle(const fs::path& raw, const Shape& sh, const std::vector<RenderedScene>& scenes,
                    std::string* why) {
  auto w = csv::Writer::createAtomic((raw / "bundle.csv").string(), why);
  if (!w) return false;
  std::vector<std::string> h = kRawBundleHeader;
  for (int t = 0; t < sh.targets; ++t) {
    h.push_back("error_m_" + std::to_string(t));
    h.push_back("nees_" + std::to_string(t));
  }
  w->row(h);
  for (const RenderedScene& s : scenes)
    for (const RenderedRun& r : s.runs)
      for (const RenderedBundleCheckpoint& k : r.bundle) {
        w->field(s.scene).field(toString(r.method)).field(toString(r.fusion)).field(k.frame);
        w->field(k.keyframes).field(k.iterations);
        for (double v :
             {k.rms_px, k.focal_rel, k.focal_sd, k.baseline_rel, k.baseline_sd, k.scale_drift})
          w->field(v);
        w->field(k.error);
        for (int t = 0; t < sh.targets; ++t) {
          optField(w.get(), t < static_cast<int>(k.error_m.size()) ? k.error_m[t] : kNaN);
          optField(w.get(), t < static_cast<int>(k.nees.size()) ? k.nees[t] : kNaN);
        }
        w->endRow();
      }
  return w->commit(why);
}

bool writeRaw(const std::string& dir, const json& params, const Shape& sh,
              const std::vector<RenderedScene>& scenes, std::string* why) {
  const fs::path raw = fs::path(dir) / "raw";
  auto ws = csv::Writer::createAtomic((raw / "scenes.csv").string(), why);
  auto wr = csv::Writer::createAtomic((raw / "runs.csv").string(), why);
  auto wf = csv::Writer::createAtomic((raw / "frames.csv").string(), why);
  if (!ws || !wr || !wf) return false;
  ws->row({"scene", "tag", "id", "x", "y", "size_m", "yaw"});
  wr->row({"scene", "method", "fusion", "baseline_step_m", "frames_with_detections"});
  std::vector<std::string> fh{"scene", "method", "fusion", "frame",
                              "x",     "y",      "theta",  "distance_m"};
  for (int t = 0; t < sh.targets; ++t) {
    fh.push_back("error_m_" + std::to_string(t));
    fh.push_back("nees_" + std::to_string(t));
  }
  wf->row(fh);
  for (const RenderedScene& s : scenes) {
    for (std::size_t t = 0; t < s.tags.size(); ++t)
      ws->field(s.scene)
          .field(static_cast<int>(t))
          .field(s.tags[t].id)
          .field(s.tags[t].position.x())
          .field(s.tags[t].position.y())
          .field(s.tags[t].size_m)
          .field(s.tags[t].yaw)
          .endRow();
    for (const RenderedRun& r : s.runs) {
      wr->field(s.scene)
          .field(toString(r.method))
          .field(toString(r.fusion))
          .field(r.baseline_step_m)
          .field(r.frames_with_detections)
          .endRow();
      for (std::size_t k = 0; k < r.poses.size(); ++k) {
        wf->field(s.scene).field(toString(r.method)).field(toString(r.fusion));
        wf->field(static_cast<int>(k)).field(r.poses[k].r.x()).field(r.poses[k].r.y());
        wf->field(r.poses[k].theta).field(r.distance_m[k]);
        for (int t = 0; t < sh.targets; ++t) {
          optField(wf.get(), t < static_cast<int>(r.error_m[k].size()) ? r.error_m[k][t] : kNaN);
          optField(wf.get(), t < static_cast<int>(r.nees[k].size()) ? r.nees[k][t] : kNaN);
        }
        wf->endRow();
      }
    }
  }
  if (sh.bundle && !writeRawBundle(raw, sh, scenes, why)) return false;
  return ws->commit(why) && wr->commit(why) && wf->commit(why) &&
         writeFileAtomic(
             (raw / "study.json").string(),
             params.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n", why);
}

bool writeTiming(const std::string& dir, double wall, const std::vector<RenderedScene>& scenes,
                 std::string* why) {
  json runs = json::array();
  for (const RenderedScene& s : scenes)
    for (const RenderedRun& r : s.runs)
      runs.push_back({{"scene", s.scene},
                      {"method", toString(r.method)},
                      {"fusion", toString(r.fusion)},
                      {"seconds", r.seconds}});
  const json t{{"wall_seconds", wall}, {"runs", runs}};
  return writeFileAtomic((fs::path(dir) / "timing.json").string(),
                         t.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n",
                         why);
}

}  // namespace

std::vector<int> renderedFrameCheckpoints(int steps) {
  std::vector<int> out;
  for (int f : {250, 500, 1000, 1500})
    if (f <= steps) out.push_back(f);
  if (out.empty() || out.back() != steps) out.push_back(steps);
  return out;
}

const std::vector<double>& renderedDistanceCheckpoints() {
  static const std::vector<double> d{0.01, 0.025, 0.05, 0.10, 0.15};
  return d;
}

std::vector<RenderedCurveSummary> summarizeRenderedStudy(const json& params,
                                                         const std::vector<RenderedScene>& scenes) {
  Shape sh;
  std::vector<RenderedCurveSummary> out;
  if (!shapeOf(params, &sh, nullptr)) return out;
  for (const Curve& c : curvesOf(sh, scenes)) {
    RenderedCurveSummary s;
    s.method = c.method;
    s.fusion = c.fusion;
    s.mean_distance_m = c.mean_distance_m;
    for (int f : renderedFrameCheckpoints(sh.steps)) s.at_frames.push_back(c.frames.at(f - 1));
    for (double d : renderedDistanceCheckpoints()) s.at_distance.push_back(atDistance(c, d));
    if (params.contains("bundle"))
      for (int f : renderedFrameCheckpoints(sh.steps))
        s.bundle_at_frames.push_back(bundleStatsAt(scenes, out.size(), f));
    out.push_back(std::move(s));
  }
  return out;
}

namespace {
/// raw/world.json: the world of a study that is not ideal and each scene's draw of it (written
/// only then; a merge recomputes nothing from it: the draws follow from the world and the scene).
bool writeWorldDraws(const std::string& dir, const json& params,
                     const std::vector<RenderedScene>& scenes, std::string* why) {
  if (!params.contains("error_world")) return true;
  json draws = json::array();
  for (const RenderedScene& s : scenes) draws.push_back({{"scene", s.scene}, {"draw", s.world}});
  const json j{{"world", params["error_world"]}, {"scenes", draws}};
  return writeFileAtomic((fs::path(dir) / "raw" / "world.json").string(), j.dump(2) + "\n", why);
}
}  // namespace

bool writeRenderedStudy(const std::string& dir, const json& params,
                        const std::vector<RenderedScene>& scenes, double wall_seconds,
                        std::string* why, bool stopped_early) {
  Shape sh;
  if (!shapeOf(params, &sh, why)) return false;
  const bool bundle = params.contains("bundle");
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "raw", ec);
  if (ec) {
    if (why) *why = dir + ": cannot create the output folder (" + ec.message() + ")";
    return false;
  }
  const std::vector<Curve> curves = curvesOf(sh, scenes);
  json summary = summaryJson(params, sh, curves, scenes.size(), stopped_early);
  if (bundle)
    for (std::size_t c = 0; c < curves.size(); ++c)
      summary["fusions"][toString(curves[c].fusion)][toString(curves[c].method)]["bundle"] =
          bundleSummary(sh, scenes, c);
  return writeRaw(dir, params, sh, scenes, why) && writeWorldDraws(dir, params, scenes, why) &&
         writeCurves(dir, curves, why) && writePerScene(dir, sh, scenes, why) &&
         (!bundle || (writeBundleTable(dir, sh, curves, scenes, why) &&
                      writeBundlePerScene(dir, scenes, why))) &&
         writeFileAtomic(
             (fs::path(dir) / "summary.json").string(),
             summary.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n", why) &&
         writeFigure((fs::path(dir) / "fig_error_vs_frames.png").string(), sh, curves,
                     scenes.size(), false, why) &&
         writeFigure((fs::path(dir) / "fig_error_vs_distance.png").string(), sh, curves,
                     scenes.size(), true, why) &&
         writeTiming(dir, wall_seconds, scenes, why);
}

// -- merge ------------------------------------------------------------------------------------

namespace {

// A slice's JSON files are a few kB (timing.json grows with the runs): at most 16 MiB.
bool readJsonFile(const std::string& path, json* out, std::string* why) {
  return readStudyJson(path, 16u << 20, "a study's JSON file", out, why);
}

/// The scenes of one slice, read back from its raw files.
class SliceReader {
 public:
  SliceReader(const Shape& sh, int first, int count, std::string* why)
      : sh_(sh), first_(first), why_(why), scenes_(count) {
    for (int s = 0; s < count; ++s) {
      scenes_[s].scene = first + s;
      scenes_[s].runs.resize(sh.fusions.size() * sh.methods.size());
      for (std::size_t i = 0; i < scenes_[s].runs.size(); ++i) {
        scenes_[s].runs[i].method = sh.methods[i % sh.methods.size()];
        scenes_[s].runs[i].fusion = sh.fusions[i / sh.methods.size()];
      }
    }
  }

  bool read(const fs::path& raw) {
    return rows(raw / "scenes.csv", 7, &SliceReader::sceneRow) &&
           rows(raw / "runs.csv", 5, &SliceReader::runRow) &&
           rows(raw / "frames.csv", 8 + 2 * static_cast<std::size_t>(sh_.targets),
                &SliceReader::frameRow) &&
           complete(raw / "frames.csv") &&
           (!sh_.bundle || rows(raw / "bundle.csv",
                                kRawBundleHeader.size() + 2 * static_cast<std::size_t>(sh_.targets),
                                &SliceReader::bundleRow));
  }
  std::vector<RenderedScene>& scenes() { return scenes_; }

 private:
  using RowFn = bool (SliceReader::*)(const csv::Reader&, const csv::Row&);

  bool rows(const fs::path& path, std::size_t columns, RowFn fn) {
    auto r = csv::Reader::open(path.string(), why_);
    if (!r) return false;
    csv::Row row;
    if (!r->next(&row)) return fail(path.string() + ": empty");
    while (r->next(&row)) {
      if (row.fields.size() != columns)
        return fail(path.string() + ":" + std::to_string(row.line) + ": expected " +
                    std::to_string(columns) + " fields, got " + std::to_string(row.fields.size()));
      if (!(this->*fn)(*r, row)) return false;
    }
    if (!r->truncation().empty()) return fail(r->truncation());
    return true;
  }
  bool fail(const std::string& what) {
    if (why_) *why_ = what;
    return false;
  }
  bool num(const csv::Reader& r, const csv::Row& row, std::size_t c, double* v) {
    return csv::parseDouble(row.fields[c], r.at(row, c), v, why_);
  }
  bool optNum(const csv::Reader& r, const csv::Row& row, std::size_t c, double* v) {
    if (row.fields[c].empty()) {
      *v = kNaN;
      return true;
    }
    return num(r, row, c, v);
  }
  bool integer(const csv::Reader& r, const csv::Row& row, std::size_t c, int* v) {
    return csv::parseInt(row.fields[c], r.at(row, c), v, why_);
  }
  RenderedScene* sceneOf(const csv::Reader& r, const csv::Row& row) {
    int s;
    if (!integer(r, row, 0, &s)) return nullptr;
    if (s < first_ || s >= first_ + static_cast<int>(scenes_.size())) {
      fail(r.at(row, 0).str() + ": scene " + std::to_string(s) +
           " is outside the slice's range in study.json");
      return nullptr;
    }
    return &scenes_[s - first_];
  }
  RenderedRun* runOf(const csv::Reader& r, const csv::Row& row) {
    RenderedScene* s = sceneOf(r, row);
    if (!s) return nullptr;
    for (RenderedRun& run : s->runs)
      if (row.fields[1] == toString(run.method) && row.fields[2] == toString(run.fusion))
        return &run;
    fail(r.at(row, 1).str() + ": unknown method/fusion '" + row.fields[1] + "/" + row.fields[2] +
         "'");
    return nullptr;
  }
  bool sceneRow(const csv::Reader& r, const csv::Row& row) {
    RenderedScene* s = sceneOf(r, row);
    SceneTag t;
    int i;
    if (!s || !integer(r, row, 1, &i) || !integer(r, row, 2, &t.id) ||
        !num(r, row, 3, &t.position.x()) || !num(r, row, 4, &t.position.y()) ||
        !num(r, row, 5, &t.size_m) || !num(r, row, 6, &t.yaw))
      return false;
    if (i != static_cast<int>(s->tags.size()))
      return fail(r.at(row, 1).str() + ": tag index out of order");
    s->tags.push_back(t);
    return true;
  }
  bool runRow(const csv::Reader& r, const csv::Row& row) {
    RenderedRun* run = runOf(r, row);
    return run && num(r, row, 3, &run->baseline_step_m) &&
           integer(r, row, 4, &run->frames_with_detections);
  }
  bool frameRow(const csv::Reader& r, const csv::Row& row) {
    RenderedRun* run = runOf(r, row);
    int k;
    Pose2 p;
    double d;
    if (!run || !integer(r, row, 3, &k) || !num(r, row, 4, &p.r.x()) || !num(r, row, 5, &p.r.y()) ||
        !num(r, row, 6, &p.theta) || !num(r, row, 7, &d))
      return false;
    if (k != static_cast<int>(run->poses.size()))
      return fail(r.at(row, 3).str() + ": frame out of order");
    std::vector<double> err(sh_.targets), q(sh_.targets);
    for (int t = 0; t < sh_.targets; ++t)
      if (!optNum(r, row, 8 + 2 * t, &err[t]) || !optNum(r, row, 9 + 2 * t, &q[t])) return false;
    run->poses.push_back(p);
    run->distance_m.push_back(d);
    run->error_m.push_back(std::move(err));
    run->nees.push_back(std::move(q));
    return true;
  }
  bool bundleRow(const csv::Reader& r, const csv::Row& row) {
    RenderedRun* run = runOf(r, row);
    RenderedBundleCheckpoint k;
    if (!run || !integer(r, row, 3, &k.frame) || !integer(r, row, 4, &k.keyframes) ||
        !integer(r, row, 5, &k.iterations) || !num(r, row, 6, &k.rms_px) ||
        !num(r, row, 7, &k.focal_rel) || !num(r, row, 8, &k.focal_sd) ||
        !num(r, row, 9, &k.baseline_rel) || !num(r, row, 10, &k.baseline_sd) ||
        !num(r, row, 11, &k.scale_drift))
      return false;
    k.error = row.fields[12];
    const std::size_t c0 = kRawBundleHeader.size();
    k.error_m.resize(sh_.targets);
    k.nees.resize(sh_.targets);
    for (int t = 0; t < sh_.targets; ++t)
      if (!optNum(r, row, c0 + 2 * t, &k.error_m[t]) || !optNum(r, row, c0 + 1 + 2 * t, &k.nees[t]))
        return false;
    run->bundle.push_back(std::move(k));
    return true;
  }
  bool complete(const fs::path& path) {
    for (const RenderedScene& s : scenes_)
      for (const RenderedRun& run : s.runs)
        if (static_cast<int>(run.poses.size()) != sh_.steps)
          return fail(path.string() + ": scene " + std::to_string(s.scene) + ", " +
                      toString(run.method) + " with " + toString(run.fusion) + " has " +
                      std::to_string(run.poses.size()) + " frames, expected " +
                      std::to_string(sh_.steps));
    return true;
  }

  const Shape& sh_;
  int first_;
  std::string* why_;
  std::vector<RenderedScene> scenes_;
};

/// The study parameters without the slice's own range: what every slice must share.
json sliceKey(json p) {
  p.erase("first_scene");
  p.erase("scenes");
  return p;
}

/// A slice's timing.json: its wall time added to *wall, each run's seconds set; false when its
/// values are not of the types nbv writes.
bool readTiming(const json& timing, std::vector<RenderedScene>* scenes, double* wall) {
  if (!timing.is_object()) return false;
  try {
    if (timing.contains("wall_seconds")) *wall += jsonNumber(timing, "wall_seconds");
    if (!timing.contains("runs")) return true;
    if (!timing["runs"].is_array()) return false;
    for (const json& t : timing["runs"]) {
      if (!t.is_object()) return false;
      const int scene = jsonInt(t, "scene");
      const double seconds = jsonNumber(t, "seconds");
      const std::string method = t.at("method").get<std::string>();
      const std::string fusion = t.at("fusion").get<std::string>();
      for (RenderedScene& s : *scenes)
        for (RenderedRun& r : s.runs)
          if (scene == s.scene && method == toString(r.method) && fusion == toString(r.fusion))
            r.seconds = seconds;
    }
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

}  // namespace

bool mergeRenderedStudies(const std::vector<std::string>& dirs, const std::string& out_dir,
                          std::string* why) {
  if (dirs.empty()) {
    if (why) *why = "no study folder to merge";
    return false;
  }
  json reference;
  double wall = 0;
  std::map<int, std::pair<std::string, RenderedScene>> all;
  for (const std::string& dir : dirs) {
    const std::string meta = (fs::path(dir) / "raw" / "study.json").string();
    json p;
    if (!fs::exists(meta)) {
      if (why) *why = meta + ": cannot open; " + kNotARenderedStudyFolder;
      return false;
    }
    if (!readJsonFile(meta, &p, why)) return false;
    if (!p.is_object()) {
      if (why) *why = meta + ": not a JSON object; " + kNotARenderedStudyFolder;
      return false;
    }
    const std::string version = p.contains("nbv_version") && p["nbv_version"].is_string()
                                    ? p["nbv_version"].get<std::string>()
                                    : "";
    if (version != NBV_VERSION) {
      if (why)
        *why = meta + ": written by " +
               (version.empty() ? std::string("an nbv without a version key") : "nbv " + version) +
               ", this is nbv " + NBV_VERSION + "; merge only slices of one build (run them again)";
      return false;
    }
    if (reference.is_null())
      reference = sliceKey(p);
    else if (sliceKey(p) != reference) {
      if (why) *why = meta + ": parameters differ from those of " + dirs.front();
      return false;
    }
    Shape sh;
    int first = 0, count = 0;
    try {
      first = jsonInt(p, "first_scene");
      count = jsonInt(p, "scenes");
    } catch (const std::exception& e) {
      if (why) *why = meta + ": " + e.what();
      return false;
    }
    if (!shapeOf(p, &sh, why)) {
      if (why) *why = meta + ": " + *why;
      return false;
    }
    // Checked before anything is allocated for them: each scene has at least one row of
    // raw/scenes.csv (its tags), so a slice claims no more scenes than that file has lines.
    const std::string scenes_csv = (fs::path(dir) / "raw" / "scenes.csv").string();
    std::size_t lines = 0;
    {
      std::ifstream sc(scenes_csv);
      for (std::string line; std::getline(sc, line);) ++lines;
    }
    std::string bad;
    if (first < 0)
      bad = "first_scene must be >= 0, got " + std::to_string(first);
    else if (count < 1 || static_cast<std::size_t>(count) + 1 > lines)
      bad = "scenes is " + std::to_string(count) + ", but raw/scenes.csv has rows for at most " +
            std::to_string(lines > 0 ? lines - 1 : 0) + " scenes";
    else if (first > std::numeric_limits<int>::max() - count)
      bad =
          "first_scene + scenes must stay below " + std::to_string(std::numeric_limits<int>::max());
    else if (sh.steps < 1)
      bad = "steps must be >= 1, got " + std::to_string(sh.steps);
    else if (sh.targets < 1 || sh.targets > kMaxSceneTags)
      bad = "targets must be in [1, " + std::to_string(kMaxSceneTags) + "], got " +
            std::to_string(sh.targets);
    if (!bad.empty()) {
      if (why) *why = meta + ": " + bad;
      return false;
    }
    SliceReader slice(sh, first, count, why);
    if (!slice.read(fs::path(dir) / "raw")) return false;
    json timing;  // the wall times, when the slice has them (they are not part of the study)
    const std::string timing_path = (fs::path(dir) / "timing.json").string();
    if (readJsonFile(timing_path, &timing, nullptr) &&
        !readTiming(timing, &slice.scenes(), &wall)) {
      if (why) *why = timing_path + ": not the wall times nbv study writes";
      return false;
    }
    for (RenderedScene& s : slice.scenes()) {
      const auto it = all.find(s.scene);
      if (it != all.end()) {
        if (why)
          *why = dir + ": scene " + std::to_string(s.scene) + " is also in " + it->second.first;
        return false;
      }
      all.emplace(s.scene, std::make_pair(dir, std::move(s)));
    }
  }
  std::vector<RenderedScene> scenes;
  for (auto& [index, v] : all) {
    if (!scenes.empty() && index != scenes.back().scene + 1) {
      if (why)
        *why = "scenes " + std::to_string(scenes.back().scene + 1) + " to " +
               std::to_string(index - 1) + " are in none of the folders (a gap between " +
               all.at(scenes.back().scene).first + " and " + v.first + ")";
      return false;
    }
    scenes.push_back(std::move(v.second));
  }
  json params = reference;
  params["first_scene"] = scenes.front().scene;
  params["scenes"] = static_cast<int>(scenes.size());
  return writeRenderedStudy(out_dir, params, scenes, wall, why);
}

}  // namespace nbv
