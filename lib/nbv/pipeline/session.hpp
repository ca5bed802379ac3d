// One localization session over stereo frames, shared by `nbv run` (rendered, closed loop) and
// `nbv replay` (recorded): AprilTag detections -> stereo association -> triangulation and
// covariance (eq. 1, 7) -> per-target Kalman fusion (eq. 3-6) -> next best view (Algorithm 1),
// with every output file written as frames come (a stopped run keeps what it computed).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/detect/tag_tracker.hpp"
#include "nbv/filter/fusion.hpp"
#include "nbv/planning/planner.hpp"
#include "nbv/stereo/detector_noise.hpp"

namespace nbv {

/// The bundle adjustment's defaults where the loop runs it (run, replay and study --bundle;
/// lib/doc/bundle.md): the detector's corner noise, px, and the keyframe spacing, px (chosen on
/// the default scene and scenes 12 to 20, measured on scenes 21 to 30).
constexpr double kBundleCornerPx = 0.05;
constexpr double kBundleKeyframePx = 2.0;

/// summary.json's "shared_errors" (and nbv detect --json's): what the fusions considered and
/// where it came from.
nlohmann::json sharedErrorsJson(const SharedErrors& shared, const std::string& source);

/// The fusions' observation of measurement m from `pose` (R_CtoG its rotation) in `frame`; with
/// `shared`, the shared errors' column sensitivity (stereo/shared_errors.hpp) at the mean of the
/// two eyes' rows, with the odometry's pose sensitivity G when given.
Observation observationOf(const StereoRig& rig, const Pose2& pose, const Mat2& R_CtoG,
                          const TagMeasurement& m, int frame, bool shared,
                          const PoseSensitivity* G);

/// Default cell margin for detected columns, px (see lib/doc/fusions.md, "Fusions").
constexpr double kDetectedCellMarginPx = 0.35;

/// The pixel measurement of a session. Integer: the paper's floor(u) + 0.5 only (kalman and
/// cells). Subpixel: besides, the continuous detected columns go to the sub-pixel fusion, which
/// then runs beside kalman and cells (those still use floor(u) + 0.5).
enum class Pixels { Integer, Subpixel };
const char* toString(Pixels p);
std::optional<Pixels> parsePixels(const std::string& name);

struct SessionOptions {
  StereoRig rig;
  PixelNoise noise;
  DetectorOptions detector;
  /// The defaults are the most accurate configuration measured on rendered scenes (README):
  /// centroid, driven by the subpixel fusion of the continuous columns.
  Method method = Method::Centroid;
  /// The fusion that drives the planner and fills observations.csv's est_/cov_ columns; every
  /// fusion is computed side by side on the same observations and reported in summary.json.
  Fusion fusion = Fusion::Subpixel;
  /// Subpixel adds the sub-pixel fusion (required by fusion = Subpixel).
  Pixels pixels = Pixels::Subpixel;
  /// The detector noise model of the sub-pixel fusion and where it came from (summary.json).
  DetectorNoise detector_noise;
  std::string detector_noise_source = "built-in";
  /// Cells of detected (rendered or recorded) columns: the margin covers the detector's error
  /// (measured on renders: about 0.07 px sd, -0.05 px bias, strongly correlated across frames).
  CellOptions cells{kDetectedCellMarginPx};
  /// Rig and noise are overwritten with the above; the barrier weight is the default fusion's,
  /// as `nbv run` has it.
  PlannerOptions planner = [] {
    PlannerOptions o;
    o.flow.rho = defaultRho(Fusion::Subpixel);
    return o;
  }();
  /// The errors shared by every frame and tag (calibration, odometry drift) every fusion
  /// considers (stereo/shared_errors.hpp, lib/doc/fusions.md "Shared errors"); none by default,
  /// which is today's session bit for bit. `shared_source` says where they came from
  /// (summary.json's shared_errors.source).
  SharedErrors shared;
  std::string shared_source;
  std::optional<std::vector<int>> known_ids;  ///< tag ids of the scene, when known
  std::map<int, Vec2> truth;                  ///< ground truth per tag id (may be empty)
  std::string out_dir;
  int dump_every = 0;              ///< annotated frames every N frames (0: none)
  bool recommend_columns = false;  ///< trajectory.csv gets nbv_x,nbv_y,nbv_theta (replay)
  /// observations.csv and trajectory.csv end with timestamp_ns, and annotated frames are named
  /// NNNNNN_<timestamp_ns>.png, from setFrameTimestamp (replay of a recorded sequence).
  bool timestamp_column = false;
  TrackerOptions tracker;  ///< detection around the previous frame's tags
  /// When set, gets the annotated frame (as written by dump_every) every frame_sink_every frames,
  /// e.g. a video; returning false (with *why) stops the session like a failed write.
  std::function<bool(int frame, const cv::Mat& image, std::string* why)> frame_sink;
  int frame_sink_every = 1;
  bool isValid(std::string* why) const;
};

/// The rules of SessionOptions::isValid the app also checks where it reads the options (it adds
/// its option names to *why, which speaks of the values): the subpixel fusion reads the
/// continuous detected columns (Pixels::Subpixel); frames are dumped every N >= 0 frames.
bool checkFusionPixels(Fusion fusion, Pixels pixels, std::string* why);
bool checkDumpEvery(int every, std::string* why);

/// Wall time spent per stage, seconds (render is filled in by the closed loop).
struct StageTimes {
  double render = 0, detect = 0, estimate = 0, plan = 0, frame_io = 0;
};

struct FrameReport {
  StereoFrameResult result;  ///< measurements and rejections of this frame
  bool planned = false;      ///< false while no target has been seen
  PlanResult plan;           ///< the controller's decision after this frame
};

class Session {
 public:
  /// Creates out_dir, observations.csv and trajectory.csv. nullptr with *why on failure.
  static std::unique_ptr<Session> create(const SessionOptions& options, std::string* why);
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Detects the tags of one eye with that eye's tracker. The two eyes may be
  /// detected concurrently from two threads.
  std::vector<TagDetection> detectEye(Eye eye, const cv::Mat& image);
  /// Detects tags in both images, the right on a second thread.
  void detectPair(const cv::Mat& left, const cv::Mat& right, std::vector<TagDetection>* dl,
                  std::vector<TagDetection>* dr);
  /// Associates, fuses, logs and plans one frame observed from `pose`. False with *why only when
  /// an output file cannot be written; a frame without detections is logged, not an error.
  bool processFrame(int frame, const Pose2& pose, const cv::Mat& left, const cv::Mat& right,
                    const std::vector<TagDetection>& dl, const std::vector<TagDetection>& dr,
                    FrameReport* report, std::string* why);
  /// The recorded clock of the frames processed next (timestamp_column); std::nullopt: none.
  void setFrameTimestamp(std::optional<std::int64_t> ns) { timestamp_ns_ = ns; }
  /// Counts a frame that could not be used at all (replay: unreadable image, ...).
  void skipFrame(int frame, const std::string& why);
  /// Writes summary.json (with the members of the object `extra` merged in at the top level).
  bool finish(const nlohmann::json& extra, std::string* why);

  /// The estimates of the fusion in use (SessionOptions::fusion).
  const std::map<int, TargetEstimate>& estimates() const { return fusion().estimates(); }
  /// The fusion in use, or any fusion computed side by side.
  const FusionMap& fusion() const { return *fusions_[active_]; }
  const FusionMap* fusion(Fusion f) const;
  std::vector<TargetEstimate> estimateList() const;
  StageTimes& times() { return times_; }
  int frames() const { return frames_; }
  double distance() const { return distance_; }
  /// Mean over estimated targets with known truth of |x_hat - x| (NaN when none).
  double meanError() const;
  /// Largest trace among the estimates (NaN when none).
  double worstTrace() const;
  double meanTrace() const;
  /// min_i g_i (eq. 12) of the true targets (or the estimates, without truth) at every frame so
  /// far.
  double minFovConstraint() const { return min_g_; }
  const AprilTagDetector& detector(Eye eye) const {
    return eye == Eye::Left ? *det_left_ : *det_right_;
  }
  /// Rejected detections so far by reason (stereo_association's names).
  const std::map<std::string, int>& rejections() const { return rejected_; }
  /// Why observations left no estimate: rejections() and, when the driving fusion refused
  /// observations it was given, "rejected_by_<fusion>_fusion" with their count.
  std::map<std::string, int> rejectionsWithFusion() const;
  /// One eye's tracker: the closed loop asks it which windows the next detection reads.
  TagTracker& tracker(Eye eye) { return eye == Eye::Left ? *track_left_ : *track_right_; }
  /// Full-image and window detections so far, both eyes.
  int fullDetections() const {
    return track_left_->fullDetections() + track_right_->fullDetections();
  }
  int windowDetections() const {
    return track_left_->windowDetections() + track_right_->windowDetections();
  }

 private:
  Session() = default;
  struct Files;
  // The steps of processFrame: associate and fuse (the estimate of the fusion in use after
  // each measurement), log observations.csv, the field-of-view margin, plan, log
  // trajectory.csv, the annotated frame.
  std::vector<TargetEstimate> fuse(int frame, const Pose2& pose,
                                   const std::vector<TagDetection>& dl,
                                   const std::vector<TagDetection>& dr, FrameReport* rep);
  bool logObservations(int frame, const Pose2& pose, const FrameReport& rep,
                       const std::vector<TargetEstimate>& fused, std::string* why);
  void trackFovConstraint(const Pose2& pose);
  void plan(const Pose2& pose, FrameReport* rep);
  bool logTrajectory(int frame, const Pose2& pose, const FrameReport& rep, std::string* why);
  bool dumpFrame(int frame, const Pose2& pose, const cv::Mat& left, const cv::Mat& right,
                 const std::vector<TagDetection>& dl, const std::vector<TagDetection>& dr,
                 const FrameReport& rep, std::string* why);
  SessionOptions opt_;
  std::unique_ptr<AprilTagDetector> det_left_, det_right_;
  std::unique_ptr<TagTracker> track_left_, track_right_;
  std::unique_ptr<Planner> planner_;
  std::unique_ptr<Files> files_;
  std::vector<std::unique_ptr<FusionMap>> fusions_;  // every fusion, side by side
  std::size_t active_ = 0;                           // the one in use
  StageTimes times_;
  int frames_ = 0, frames_without_detections_ = 0;
  std::vector<std::pair<int, std::string>> skipped_;
  std::map<std::string, int> rejected_;
  double distance_ = 0;
  std::optional<Pose2> last_pose_;
  PoseSensitivity pose_sensitivity_;  ///< the odometry pose's G (with shared odometry errors)
  std::vector<Pose2> path_;
  double min_g_ = 1e300;
  std::optional<std::int64_t> timestamp_ns_;
};

/// The end of a run or replay: summary.json with `extra` merged in. Returns ok when it is
/// written; otherwise false, with *why (may be null) set to the write's error unless an earlier
/// one (ok false) is already there.
bool endSession(Session& session, const nlohmann::json& extra, bool ok, std::string* why);

}  // namespace nbv
