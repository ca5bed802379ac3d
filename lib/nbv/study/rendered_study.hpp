// The rendered study (`nbv study`): the paper's study design (Sec. V: random target layouts, every
// planning method, every fusion driving its own trajectories) run through the closed loop of
// `nbv run` (render -> detect -> triangulate -> fuse -> next best view), recording each target's
// error and NEES after every frame. The files it writes and their merge: rendered_study_report.hpp.
#pragma once

#include <atomic>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "nbv/pipeline/session.hpp"
#include "nbv/scene/scene_layout.hpp"
#include "nbv/sim/world.hpp"

namespace nbv {

/// How RenderedStudyOptions::isValid names its values in messages ("the number of scenes must be
/// >= 1, got 0"): phrases an application can follow with the option that sets each value.
constexpr const char* kRenderedScenes = "the number of scenes";
constexpr const char* kRenderedFirstScene = "the first scene";
constexpr const char* kRenderedSteps = "the number of frames";
constexpr const char* kRenderedThreads = "the number of threads";
constexpr const char* kRenderedSceneList = "the scene files";
constexpr const char* kRenderedTargets = "the number of tags per scene";
constexpr const char* kRenderedTagSize = "the tag size";

/// True when this build has the bundle adjustment (Ceres found): RenderedStudyOptions::bundle.
bool renderedStudyBundleSupported();

/// `study --bundle`: each run runs the bundle adjustment (lib/doc/bundle.md; what `run --bundle`
/// runs at the end) on its frames so far at each frame checkpoint of the report (frames 250, 500,
/// 1000, 1500 it reaches and its last frame).
struct RenderedBundleOptions {
  bool enabled = false;
  double corner_px = kBundleCornerPx;      ///< BundleOptions::corner_sigma_px
  double keyframe_px = kBundleKeyframePx;  ///< BundleOptions::keyframe_px
};

struct RenderedStudyOptions {
  /// Scene i is the random layout of seed i (what `nbv scene --random --seed i` draws with the
  /// same targets and tag size); a run covers scenes first_scene .. first_scene + scenes - 1.
  int first_scene = 1;
  int scenes = 10;
  RandomSceneOptions layout;  ///< targets and tag size (the seed is the scene's index)
  /// When not empty, the study's scenes instead of random layouts: scene i is scene_list[i]
  /// (first_scene + scenes at most its size), named in the parameters by scene_names[i].
  std::vector<Scene> scene_list;
  std::vector<std::string> scene_names;
  std::vector<Method> methods{Method::Supremum, Method::Centroid, Method::Circle, Method::Straight};
  /// Each fusion drives its own trajectories: every method runs once per fusion and scene.
  std::vector<Fusion> fusions{Fusion::Kalman, Fusion::Cells, Fusion::Subpixel};
  int steps = 1500;  ///< frames per run
  /// The session of each driving fusion (its pixels, rho, cells, detector, step, ...); the method,
  /// the truth, the output folder and the baselines' step are set per run. A fusion missing here
  /// uses SessionOptions{} with that fusion.
  std::map<Fusion, SessionOptions> sessions;
  SessionOptions sessionFor(Fusion f) const;
  /// Closed loops run side by side (0: all cores). Each loop then renders its eyes one after the
  /// other; with one thread, the eyes run in parallel as in `nbv run`.
  int threads = 0;
  /// The sessions' own files go to a subfolder of this per run, removed when the run ends.
  std::string scratch_dir;
  /// The world's error sources (lib/doc/world.md), drawn per scene from (world seed, scene
  /// index); the ideal world (the default) is the study of before, file for file. Any other is
  /// recorded in parameters() as "error_world" and per scene in raw/world.json.
  World world;
  /// Off (the default): the study of before, file for file. On: recorded in parameters() as
  /// "bundle", the bundle's figures beside the fused ones (rendered_study_report.hpp).
  RenderedBundleOptions bundle;
  bool isValid(std::string* why = nullptr) const;
  /// Everything that makes two runs parts of one study (not the scene range, threads or folders):
  /// what trials/study.json records and a merge compares.
  nlohmann::json parameters() const;
};

/// Scene `index` of a study: the random layout of seed `index`, or scene_list[index].
std::optional<Scene> studyScene(const RenderedStudyOptions& options, int index, std::string* why);

/// One method driven by one fusion on one scene: per frame (observation) where it was observed
/// from, the distance traveled to get there and each tag's error and NEES (NaN while the tag has
/// no estimate, or NEES NaN when its covariance is not positive definite).
/// The bundle adjustment of one run on its first `frame` frames: each tag's error and NEES (scene
/// order; NaN: not estimated) and the rig correction's focal length and baseline with their sigmas.
struct RenderedBundleCheckpoint {
  int frame = 0;      ///< frames so far
  std::string error;  ///< why there is no estimate (no tag seen in both eyes); empty: estimated
  std::vector<double> error_m, nees;
  int keyframes = 0, iterations = 0;
  double rms_px = 0;  ///< reprojection RMS
  double focal_rel = 0, focal_sd = 0, baseline_rel = 0, baseline_sd = 0, scale_drift = 0;
  double seconds = 0;  ///< solve + covariance (timing.json only)
};

struct RenderedRun {
  Method method = Method::Supremum;
  Fusion fusion = Fusion::Kalman;
  double baseline_step_m = 0;  ///< the baselines' travel per frame (gradient methods: 0)
  int frames_with_detections = 0;
  std::vector<Pose2> poses;
  std::vector<double> distance_m;
  std::vector<std::vector<double>> error_m, nees;  ///< [frame][tag, scene order]
  double seconds = 0;                              ///< wall time (timing.json only)
  std::vector<RenderedBundleCheckpoint> bundle;    ///< study --bundle: per frame checkpoint
};

struct RenderedScene {
  int scene = 0;
  std::vector<SceneTag> tags;  ///< ground truth
  /// The scene's draw of a world that is not ideal (realizationJson), null otherwise.
  nlohmann::json world;
  /// For each fusion (options order) each method (options order): fusion_index * methods + i.
  std::vector<RenderedRun> runs;
};

struct RenderedProgress {
  int runs_done = 0, runs = 0;
  long frames_done = 0, frames = 0;
};

/// Runs scenes first_scene .. first_scene + scenes - 1, every (scene, fusion, method) a closed loop
/// of `steps` frames; the baselines of a scene and fusion travel, per frame, the farther gradient
/// method's total distance divided by steps - 1 (the point study's rule, Sec. V; without a
/// gradient method the session's step). Results in scene order, identical whatever the thread
/// count. progress is called from the workers, serialized. When *stop is raised the loops running
/// stop and only the scenes finished before form the result (a prefix of the range, which merges
/// with a rerun of the rest). False with *why when a scene cannot be drawn or a loop fails.
bool runRenderedStudy(const RenderedStudyOptions& options,
                      const std::function<void(const RenderedProgress&)>& progress,
                      const std::atomic<bool>* stop, std::vector<RenderedScene>* scenes,
                      std::string* why);

}  // namespace nbv
