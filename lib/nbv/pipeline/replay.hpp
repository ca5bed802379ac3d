// `nbv replay`: the estimator on a recorded stereo sequence (nbv's own or EuRoC/ASL layout), with
// the controller's recommendation of where to move next at every frame.
#pragma once

#include "nbv/io/rosbag_sequence.hpp"

#include <atomic>
#include <functional>
#include <map>
#include <string>

#include "nbv/pipeline/replay_shared.hpp"
#include "nbv/pipeline/session.hpp"

namespace nbv {

struct ReplayOptions {
  std::string sequence_dir;
  std::string rig_path;    ///< "" = SEQ/rig.yaml
  SessionOptions session;  ///< rig, truth and known ids come from the sequence
  BagOptions bag;          ///< a ROS 1 bag's image topics and pairing (sequence_dir a .bag)
  /// When set, called after each frame is processed with its report (the associated detections
  /// and their corners); has_pose is false when the sequence has no poses (the pose is then the
  /// origin): what the bundle adjustment collects.
  std::function<void(int frame, const Pose2& pose, bool has_pose, const FrameReport&)> on_report;
  /// When set, called once before summary.json is written with the options the session ran
  /// with (the sequence's rig, rectified, and its truth); the members it adds to *extra join
  /// summary.json's. False with *why fails the replay like a failed write.
  std::function<bool(const SessionOptions& session, nlohmann::json* extra, std::string* why)>
      before_summary;
  /// The shared errors given instead of the sequence's (replay_shared.hpp has the rules).
  ReplayShared shared;
};

/// The warning of a sequence without poses (`sequence` named): every frame is taken from the
/// origin, as a rig that never moves.
std::string noPosesWarning(const std::string& sequence);

struct ReplayProgress {
  std::size_t frame = 0, frames = 0;
  double mean_trace = 0, mean_error_m = 0, fps = 0;
  std::string skipped;  ///< non-empty when this frame was skipped: why
  std::string warning;  ///< non-empty for a problem of the sequence worked around (file named)
};

struct ReplayStats {
  int frames = 0, skipped = 0;
  int frames_with_detections = 0;  ///< frames where either eye detected a tag
  std::string conversion;          ///< how stored images were converted (toGray8), "" if not
  bool rectified = false, stopped = false;
  double wall_s = 0;
  int targets_localized = 0;  ///< tags with an estimate at the end
  /// Rejected detections by reason (stereo_association's names, e.g. "non_positive_disparity"),
  /// and the observations the driving fusion refused (Session::rejectionsWithFusion).
  std::map<std::string, int> rejections;
};

/// Streams the sequence through the session (one pair in memory at a time). Frames that cannot
/// be used are reported through progress and counted; the sequence as a whole failing to open
/// returns false with *why naming the file (and line).
bool replaySequence(const ReplayOptions& options,
                    const std::function<void(const ReplayProgress&)>& progress,
                    const std::atomic<bool>* stop, ReplayStats* stats, std::string* why);

}  // namespace nbv
