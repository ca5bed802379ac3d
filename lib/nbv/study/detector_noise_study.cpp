#include "nbv/study/detector_noise_study.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <opencv2/core.hpp>
#include <sstream>

#include "nbv/detect/stereo_association.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/io/yaml_reader.hpp"
#include "nbv/pipeline/session.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv/sim/split_mix64.hpp"

namespace nbv {

bool DetectorNoiseStudyOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  if (frames < 3)
    msg << "frames must be >= 3, got " << frames;
  else if (paths < 1)
    msg << "paths must be >= 1, got " << paths;
  else if (random_poses < 0)
    msg << "random poses must be >= 0, got " << random_poses;
  else if (!(step_m > 0.0) || !std::isfinite(step_m))
    msg << "step must be positive, got " << step_m;
  else if (!(start_spread_m >= 0.0) || !(heading_spread_rad >= 0.0) || !(margin_px >= 0.0))
    msg << "spreads and margin must be >= 0";
  else if (!(outlier_px > 0.0))
    msg << "outlier threshold must be > 0, got " << outlier_px;
  else if (!detector.isValid(why))
    return false;
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

namespace {

// The residuals of one stereo frame: per known tag id, detected minus projected column per eye.
// Tags in view that were not measured count as missed. With sizes (a rendered scene), a tag that
// another, nearer tag may hide in either image (their column spans f s / z around the centres,
// widened by 5 px, overlap) is left out: its centre measures the occlusion, not the detector.
struct FrameResiduals {
  std::map<int, std::array<double, 2>> r;
  int missed = 0, occluded = 0, outliers = 0;
};

bool occluded(const StereoRig& rig, const Pose2& pose,
              const std::vector<std::pair<int, Vec2>>& truth, const std::vector<double>& sizes,
              std::size_t i) {
  if (sizes.empty()) return false;
  const Vec2 pi = pose.toCamera(truth[i].second);
  auto ui = projectGlobal(rig, pose, truth[i].second);
  if (!ui) return false;
  for (std::size_t j = 0; j < truth.size(); ++j) {
    if (j == i) continue;
    const Vec2 pj = pose.toCamera(truth[j].second);
    auto uj = projectGlobal(rig, pose, truth[j].second);
    if (!uj || !(pj.y() < pi.y())) continue;
    const double reach = 0.5 * rig.focal_px * (sizes[i] / pi.y() + sizes[j] / pj.y()) + 5.0;
    if (std::abs(ui->x() - uj->x()) < reach || std::abs(ui->y() - uj->y()) < reach) return true;
  }
  return false;
}

// `associated` (optional) receives the association's measurements, for a planned path's fusion.
FrameResiduals measureFrame(const std::vector<TagDetection>& dl,
                            const std::vector<TagDetection>& dr, const StereoRig& rig,
                            const Pose2& pose, const std::vector<std::pair<int, Vec2>>& truth,
                            const std::vector<double>& sizes, double min_margin,
                            double view_margin_px, double outlier_px,
                            StereoFrameResult* associated = nullptr) {
  std::vector<int> ids;
  for (const auto& [id, x] : truth) ids.push_back(id);
  const StereoFrameResult res =
      associate(dl, dr, rig, PixelNoise{}, pose, &ids, min_margin, DetectorOptions{}.min_border_px);
  if (associated) *associated = res;
  FrameResiduals out;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const auto& [id, x] = truth[i];
    if (!inCommonView(rig, pose.toCamera(x), view_margin_px)) continue;
    if (occluded(rig, pose, truth, sizes, i)) {
      ++out.occluded;
      continue;
    }
    const TagMeasurement* m = nullptr;
    for (const auto& mm : res.measurements)
      if (mm.id == id) m = &mm;
    auto u = projectGlobal(rig, pose, x);
    if (!m || !u) {
      ++out.missed;
      continue;
    }
    const std::array<double, 2> r = {m->left.centre.x - u->x(), m->right.centre.x - u->y()};
    if (std::abs(r[0]) > outlier_px || std::abs(r[1]) > outlier_px) {
      ++out.outliers;
      continue;
    }
    out.r[id] = r;
  }
  return out;
}

// Series per tag over consecutive frames; a frame without the tag closes its series. Each series
// also keeps its tag's truth and the rig's poses (a CoverageTrack, for the calibration N7).
class SeriesBuilder {
 public:
  void add(const FrameResiduals& f, const StereoRig& rig, const Pose2& pose,
           const std::vector<std::pair<int, Vec2>>& truth) {
    for (auto it = open_.begin(); it != open_.end();) {
      if (!f.r.count(it->first)) {
        done_.push_back(std::move(it->second));
        it = open_.erase(it);
      } else {
        ++it;
      }
    }
    for (const auto& [id, r] : f.r) {
      CoverageTrack& t = open_[id];
      if (t.poses.empty()) {
        t.rig = rig;
        for (const auto& [tid, x] : truth)
          if (tid == id) t.truth = x;
      }
      t.poses.push_back(pose);
      t.residuals.left.push_back(r[0]);
      t.residuals.right.push_back(r[1]);
    }
  }
  void close() {
    for (auto& [id, t] : open_) done_.push_back(std::move(t));
    open_.clear();
  }
  const std::vector<CoverageTrack>& tracks() const { return done_; }
  std::vector<ResidualSeries> series() const {
    std::vector<ResidualSeries> out;
    out.reserve(done_.size());
    for (const CoverageTrack& t : done_) out.push_back(t.residuals);
    return out;
  }

 private:
  std::map<int, CoverageTrack> open_;
  std::vector<CoverageTrack> done_;
};

// `truth` and `half_size_m`: the clock's unit, the mean image change (N6) per frame of the tags
// along the paths.
/// The clock of (N2): the coefficients are per frame of the paths, so one step is the mean image
/// change (N6) per frame of the tags in view along them. Adds paths[first..]'s changes and moves.
void addClock(const std::vector<std::vector<Pose2>>& paths, std::size_t first, const StereoRig& rig,
              const std::vector<std::pair<int, Vec2>>& truth, double half_size_m, double* change,
              double* moves) {
  for (std::size_t p = first; p < paths.size(); ++p)
    for (std::size_t k = 1; k < paths[p].size(); ++k)
      for (const auto& [id, x] : truth) {
        if (!inCommonView(rig, paths[p][k].toCamera(x), 0.0)) continue;
        if (const auto m = imageChangePx(rig, paths[p][k - 1], paths[p][k], x, half_size_m)) {
          *change += *m;
          *moves += 1;
        }
      }
}

bool fitReport(const SeriesBuilder& moving_tracks, const std::vector<ResidualSeries>& random,
               double change, double moves, double half_size_m, DetectorNoiseReport* rep,
               std::string* why) {
  std::vector<ResidualSeries> moving = moving_tracks.series();
  rep->moving = residualStats(moving);
  rep->random = residualStats(random);
  // mu from every sample; the correlation and bias from the moving series.
  for (const auto& s : random) moving.push_back(s);
  if (!fitDetectorNoise(moving, &rep->model, why)) {
    if (why) *why = "cannot fit the detector noise model: " + *why;
    return false;
  }
  rep->model.clock_half_size_m = half_size_m;
  rep->model.step_image_px = moves > 0 ? change / moves : 0.0;
  rep->coverage = calibrateCoverage(moving_tracks.tracks(), rep->model);
  rep->model = scaledNoise(rep->model, rep->coverage.factor);
  return true;
}

}  // namespace

namespace {

// The study of a rendered scene: its truth, the random poses near the start, and the moving
// paths, each frame rendered, detected and measured against the projected truth.
class SceneStudy {
 public:
  SceneStudy(const Scene& scene, const DetectorNoiseStudyOptions& opt, StereoRenderer* renderer,
             AprilTagDetector* detector, DetectorNoiseReport* rep,
             const std::function<void(const NoiseStudyProgress&)>& progress,
             const std::atomic<bool>* stop)
      : scene_(scene),
        opt_(opt),
        renderer_(*renderer),
        detector_(*detector),
        rep_(*rep),
        progress_(progress),
        stop_(stop),
        rng_(opt.seed),
        prog_{0, opt.random_poses + opt.paths * opt.frames} {
    for (const auto& t : scene.tags) {
      truth_.emplace_back(t.id, t.position);
      sizes_.push_back(t.size_m);
      centroid_ += t.position;
    }
    centroid_ /= static_cast<double>(scene.tags.size());
  }
  bool stopped() const { return stop_ && stop_->load(); }
  const std::vector<std::pair<int, Vec2>>& truth() const { return truth_; }
  /// Half the tags' mean size: h of the clock (N6).
  double halfSize() const {
    double sum = 0.0;
    for (double s : sizes_) sum += s;
    return 0.5 * sum / static_cast<double>(sizes_.size());
  }

  // Independent random poses: each residual its own series.
  bool randomPoses(std::vector<ResidualSeries>* random, std::string* why) {
    for (int i = 0; i < opt_.random_poses && !stopped(); ++i) {
      Pose2 p;
      if (!randomPose(&p)) {
        if (why)
          *why = "no pose near the start sees every tag " + std::to_string(opt_.margin_px) +
                 " px inside both images";
        return false;
      }
      FrameResiduals f;
      if (!measure(p, nullptr, nullptr, &f, nullptr, why)) return false;
      for (const auto& [id, r] : f.r) random->push_back(ResidualSeries{{r[0]}, {r[1]}});
    }
    return true;
  }

  // One moving path of opt.frames frames (a walk ends early when a tag leaves the view). A planned
  // path moves as `nbv run` does with its defaults: a cells fusion of the path's own detections
  // and the supremum planner.
  bool path(int index, SeriesBuilder* moving, std::string* why) {
    const bool planned = opt_.path_kind == NoisePaths::Planned;
    Pose2 p = scene_.start;
    if (!planned) p.theta = lookAt(p.r);
    if ((index > 0 || !allInView(p)) && !randomPose(&p)) {
      if (why) *why = "no pose near the start sees every tag";
      return false;
    }
    double direction = p.theta + 0.8 * rng_.symmetric();
    TagTracker track_left(detector_, opt_.tracker), track_right(detector_, opt_.tracker);
    const SessionOptions run;
    const auto fusion =
        makeFusion(run.fusion, scene_.rig, run.cells, run.detector_noise, run.noise);
    const auto planner = makePlanner(run.method, runPlannerOptions(run));
    StereoFrameResult associated;
    rep_.paths.emplace_back();
    for (int k = 0; k < opt_.frames && !stopped(); ++k) {
      if (k > 0 && !planned) {
        direction += 0.02 * rng_.normal();
        p.r += opt_.step_m * Vec2(std::cos(direction), std::sin(direction));
        p.theta = lookAt(p.r);
        if (!allInView(p)) break;
      }
      rep_.paths.back().push_back(p);
      FrameResiduals f;
      if (!measure(p, &track_left, &track_right, &f, &associated, why)) return false;
      moving->add(f, scene_.rig, p, truth_);
      if (!planned) continue;
      for (const TagMeasurement& m : associated.measurements)
        fusion->update(m.id, Observation{p, m.m, k});
      std::vector<TargetEstimate> estimates;
      for (const auto& [id, e] : fusion->estimates()) estimates.push_back(e);
      if (!estimates.empty()) p = planner->plan(p, estimates, fusion.get()).pose;
    }
    moving->close();
    return true;
  }

 private:
  bool allInView(const Pose2& p) const {
    for (const auto& [id, x] : truth_)
      if (!inCommonView(scene_.rig, p.toCamera(x), opt_.margin_px)) return false;
    return true;
  }
  double lookAt(const Vec2& r) const {
    const Vec2 d = centroid_ - r;
    return std::atan2(d.y(), d.x());
  }
  bool randomPose(Pose2* out) {
    for (int tries = 0; tries < 1000; ++tries) {
      Pose2 p;
      p.r.x() = scene_.start.r.x() + opt_.start_spread_m * rng_.symmetric();
      p.r.y() = scene_.start.r.y() + opt_.start_spread_m * rng_.symmetric();
      p.theta = wrapAngle(lookAt(p.r) + opt_.heading_spread_rad * rng_.symmetric());
      if (allInView(p)) {
        *out = p;
        return true;
      }
    }
    return false;
  }
  PlannerOptions runPlannerOptions(const SessionOptions& run) const {
    PlannerOptions o = run.planner;
    o.rig = scene_.rig;
    o.noise = run.noise;
    o.step_m = o.baseline_step_m = opt_.step_m;
    o.flow.rho = defaultRho(run.fusion);
    return o;
  }
  // Renders and measures one frame (in the trackers' windows when given, else whole images),
  // counting it in the report.
  bool measure(const Pose2& p, TagTracker* track_left, TagTracker* track_right, FrameResiduals* f,
               StereoFrameResult* associated, std::string* why) {
    if (!renderer_.render(p, &left_, &right_, why)) return false;
    *f = measureFrame(track_left ? track_left->detect(left_) : detector_.detect(left_),
                      track_right ? track_right->detect(right_) : detector_.detect(right_),
                      scene_.rig, p, truth_, sizes_, opt_.detector.min_decision_margin,
                      opt_.margin_px, opt_.outlier_px, associated);
    ++rep_.frames;
    rep_.missed += f->missed;
    rep_.occluded += f->occluded;
    rep_.outliers += f->outliers;
    rep_.detections += static_cast<int>(f->r.size());
    ++prog_.done;
    if (progress_) progress_(prog_);
    return true;
  }

  const Scene& scene_;
  const DetectorNoiseStudyOptions& opt_;
  StereoRenderer& renderer_;
  AprilTagDetector& detector_;
  DetectorNoiseReport& rep_;
  const std::function<void(const NoiseStudyProgress&)>& progress_;
  const std::atomic<bool>* stop_;
  SplitMix64 rng_;  // platform-stable draws: the built-in constants come from this study
  NoiseStudyProgress prog_;
  std::vector<std::pair<int, Vec2>> truth_;
  std::vector<double> sizes_;
  Vec2 centroid_ = Vec2::Zero();
  cv::Mat left_, right_;
};

}  // namespace

std::optional<DetectorNoiseReport> studyDetectorNoise(
    const Scene& scene, const DetectorNoiseStudyOptions& opt,
    const std::function<void(const NoiseStudyProgress&)>& progress, const std::atomic<bool>* stop,
    std::string* why) {
  return studyDetectorNoise(std::vector<Scene>{scene}, opt, progress, stop, why);
}

std::optional<DetectorNoiseReport> studyDetectorNoise(
    const std::vector<Scene>& scenes, const DetectorNoiseStudyOptions& opt,
    const std::function<void(const NoiseStudyProgress&)>& progress, const std::atomic<bool>* stop,
    std::string* why) {
  if (!opt.isValid(why)) return std::nullopt;
  if (scenes.empty()) {
    if (why) *why = "no scene to study";
    return std::nullopt;
  }
  auto detector = AprilTagDetector::create(opt.detector, why);
  if (!detector) return std::nullopt;
  DetectorNoiseReport rep;
  rep.source = scenes.front().name;
  std::vector<ResidualSeries> random;
  SeriesBuilder moving;
  double change = 0.0, moves = 0.0, half_sum = 0.0;
  const int per_scene = opt.random_poses + opt.paths * opt.frames;
  const int total = per_scene * static_cast<int>(scenes.size());
  for (std::size_t i = 0; i < scenes.size(); ++i) {
    const Scene& scene = scenes[i];
    if (scene.tags.empty()) {
      if (why) *why = scene.name + ": the scene has no tags";
      return std::nullopt;
    }
    auto renderer = StereoRenderer::create(scene, why);
    if (!renderer) return std::nullopt;
    // Scene i draws its poses from seed + i: the first scene's are those of a study of it alone.
    DetectorNoiseStudyOptions o = opt;
    o.seed = opt.seed + i;
    const int offset = per_scene * static_cast<int>(i);
    const std::function<void(const NoiseStudyProgress&)> scene_progress =
        [&progress, offset, total](const NoiseStudyProgress& p) {
          if (progress) progress(NoiseStudyProgress{offset + p.done, total});
        };
    SceneStudy study(scene, o, renderer.get(), detector.get(), &rep, scene_progress, stop);
    if (!study.randomPoses(&random, why)) return std::nullopt;
    const std::size_t first_path = rep.paths.size();
    for (int path = 0; path < opt.paths && !study.stopped(); ++path)
      if (!study.path(path, &moving, why)) return std::nullopt;
    addClock(rep.paths, first_path, scene.rig, study.truth(), study.halfSize(), &change, &moves);
    half_sum += study.halfSize();
    if (study.stopped()) break;
  }
  if (!fitReport(moving, random, change, moves, half_sum / static_cast<double>(scenes.size()), &rep,
                 why))
    return std::nullopt;
  return rep;
}

std::optional<DetectorNoiseReport> studySequenceNoise(
    const std::string& dir, const std::string& rig_path, const DetectorOptions& detector_options,
    double outlier_px, const std::function<void(const NoiseStudyProgress&)>& progress,
    const std::atomic<bool>* stop, std::string* why) {
  auto reader = SequenceReader::open(dir, rig_path, why);
  if (!reader) return std::nullopt;
  if (!reader->hasPoses() || !reader->targets()) {
    if (why) *why = dir + ": the detector-noise study needs poses.csv and targets.csv";
    return std::nullopt;
  }
  StereoRig rig = reader->rig().rig;
  std::optional<Rectifier> rectifier;
  if (reader->rig().model && reader->rig().model->canRectify()) {
    rectifier =
        Rectifier::create(*reader->rig().model, cv::Size(rig.image_width, rig.image_height), why);
    if (!rectifier) return std::nullopt;
    rig = rectifier->rectifiedRig();
  }
  auto detector = AprilTagDetector::create(detector_options, why);
  if (!detector) return std::nullopt;
  const auto& truth = *reader->targets();
  DetectorNoiseReport rep;
  rep.source = dir;
  SeriesBuilder series;
  NoiseStudyProgress prog{0, static_cast<int>(reader->size())};
  SequenceFrame frame;
  cv::Mat left, right;
  int last_index = -2;
  for (;;) {
    if (stop && stop->load()) break;
    std::string frame_why;
    const ReadStatus status = reader->next(&frame, &frame_why);
    if (status == ReadStatus::End) break;
    ++prog.done;
    if (progress) progress(prog);
    if (status == ReadStatus::Skipped) continue;
    if (frame.index != last_index + 1) {  // a gap ends every series
      series.close();
      rep.paths.emplace_back();
    }
    last_index = frame.index;
    rep.paths.back().push_back(*frame.pose);
    if (rectifier) {
      rectifier->rectify(frame.left, frame.right, &left, &right);
    } else {
      left = frame.left;
      right = frame.right;
    }
    const FrameResiduals f =
        measureFrame(detector->detect(left), detector->detect(right), rig, *frame.pose, truth, {},
                     detector_options.min_decision_margin, 0.0, outlier_px);
    ++rep.frames;
    rep.missed += f.missed;
    rep.outliers += f.outliers;
    rep.detections += static_cast<int>(f.r.size());
    series.add(f, rig, *frame.pose, truth);
  }
  series.close();
  // targets.csv has no sizes: the clock assumes the model's default tag.
  double change = 0.0, moves = 0.0;
  addClock(rep.paths, 0, rig, truth, DetectorNoise{}.clock_half_size_m, &change, &moves);
  if (!fitReport(series, {}, change, moves, DetectorNoise{}.clock_half_size_m, &rep, why)) {
    if (why) *why = dir + ": " + *why;
    return std::nullopt;
  }
  return rep;
}

DetectorNoise scaledNoise(const DetectorNoise& model, double factor) {
  DetectorNoise m = model;
  m.sigma_bias_px *= factor;
  for (Eye e : kEyes) {
    m.eye(e).sigma_ar_px *= factor;
    m.eye(e).sigma_white_px *= factor;
  }
  return m;
}

CoverageCalibration calibrateCoverage(const std::vector<CoverageTrack>& tracks,
                                      const DetectorNoise& model,
                                      const std::vector<int>& checkpoints) {
  CoverageCalibration out;
  std::vector<double> checked;  // the NEES at every checkpoint
  for (const CoverageTrack& t : tracks) {
    if (t.poses.size() != t.residuals.size()) continue;
    const StereoRig& rig = t.rig;
    SubpixelFusion fusion(rig, model);
    std::size_t next = 0;  // the next checkpoint
    for (std::size_t k = 0; k < t.poses.size() && next < checkpoints.size(); ++k) {
      const auto u = projectGlobal(rig, t.poses[k], t.truth);
      if (!u) continue;
      const TargetEstimate* e =
          fusion.update(0, static_cast<int>(k) + 1, t.poses[k], u->x() + t.residuals.left[k],
                        u->y() + t.residuals.right[k]);
      if (static_cast<int>(k) + 1 != checkpoints[next]) continue;
      ++next;
      if (!e) continue;
      const double q = nees(e->mean - t.truth, e->cov);
      if (!std::isnan(q)) checked.push_back(q);
    }
  }
  out.samples = static_cast<int>(checked.size());
  if (checked.size() < 20) return out;  // too few to place a 95% quantile
  // The smallest NEES with more than 95% of them at or below it (one more than 95%, so that the
  // scaled model keeps at least 95% inside whatever the rounding at the bound).
  const auto rank =
      std::min(checked.size() - 1,
               static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(checked.size()))));
  const auto q = checked.begin() + static_cast<std::ptrdiff_t>(rank);
  std::nth_element(checked.begin(), q, checked.end());
  out.nees_q95 = *q;
  out.factor = std::max(1.0, std::sqrt(out.nees_q95 / kNees95));
  return out;
}

namespace {

void writeStats(cv::FileStorage& fs, const char* key, const ResidualStats& st) {
  fs << key << "{";
  const EyeResidualStats* e[2] = {&st.left, &st.right};
  const char* names[2] = {"left", "right"};
  for (int i = 0; i < 2; ++i) {
    fs << names[i] << "{"
       << "samples" << static_cast<int>(e[i]->samples) << "bias_px" << e[i]->mean_px << "sd_px"
       << e[i]->sd_px;
    if (std::isfinite(e[i]->lag1_correlation)) fs << "lag1_correlation" << e[i]->lag1_correlation;
    fs << "}";
  }
  if (std::isfinite(st.eye_correlation)) fs << "eye_correlation" << st.eye_correlation;
  fs << "}";
}

}  // namespace

bool saveDetectorNoise(const std::string& path, const DetectorNoise& m,
                       const DetectorNoiseReport* report, std::string* why) {
  if (!report) return saveDetectorNoise(path, m, NoiseFileSection{}, why);
  return saveDetectorNoise(
      path, m,
      [report](cv::FileStorage& fs) {
        fs << "source" << report->source << "frames" << report->frames << "detections"
           << report->detections << "missed" << report->missed;
        if (report->random.left.samples > 0) writeStats(fs, "random_poses", report->random);
        if (report->moving.left.samples > 0) writeStats(fs, "moving_poses", report->moving);
        if (report->coverage.samples > 0) {
          fs << "coverage"
             << "{"
             << "factor" << report->coverage.factor << "samples" << report->coverage.samples;
          if (std::isfinite(report->coverage.nees_q95))
            fs << "nees_q95" << report->coverage.nees_q95;
          fs << "}";
        }
      },
      why);
}

}  // namespace nbv
