#include "nbv/pipeline/replay.hpp"

#include <chrono>
#include <nlohmann/json.hpp>

#include "nbv/io/rectify.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/pipeline/closed_loop.hpp"

namespace nbv {

namespace {
using Clock = std::chrono::steady_clock;
using ProgressFn = std::function<void(const ReplayProgress&)>;

double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The sequence's rig as the session sees it: rectified when the rig file has the full model
/// (the frames are then rectified by *rectifier), else as written.
bool replayRig(const SequenceReader& reader, StereoRig* rig, std::optional<Rectifier>* rectifier,
               std::string* why) {
  *rig = reader.rig().rig;
  if (!reader.rig().model || !reader.rig().model->canRectify()) return true;
  *rectifier =
      Rectifier::create(*reader.rig().model, cv::Size(rig->image_width, rig->image_height), why);
  if (!*rectifier) return false;
  *rig = (*rectifier)->rectifiedRig();
  return true;
}

/// The sequence's targets.csv as the session's truth. It is ground truth, never a filter: tags
/// without a row are localized and reported (their true_* columns empty), so known_ids stays
/// unset.
void replayTruth(const SequenceReader& reader, SessionOptions* so) {
  so->truth.clear();
  so->known_ids.reset();
  if (!reader.targets()) return;
  for (const auto& [id, x] : *reader.targets()) so->truth[id] = x;
}

/// Streams the frames through the session until the end, a stop (st->stopped) or an error
/// (false).
bool replayFrames(const ReplayOptions& opt, SequenceReader& reader,
                  const std::optional<Rectifier>& rectifier, Session& session,
                  const ProgressFn& progress, const std::atomic<bool>* stop, Clock::time_point t0,
                  ReplayStats* st, std::string* why) {
  SequenceFrame frame;
  cv::Mat left, right;
  std::vector<TagDetection> dl, dr;
  double last_progress = -1;
  for (;;) {
    if (stop && stop->load()) {
      st->stopped = true;
      return true;
    }
    std::string frame_why;
    const ReadStatus status = reader.next(&frame, &frame_why);
    if (status == ReadStatus::End) return true;
    ReplayProgress p{reader.position(), reader.size(), 0, 0, 0, {}, {}};
    if (status == ReadStatus::Skipped) {
      ++st->skipped;
      session.skipFrame(frame.index, frame_why);
      p.skipped = frame_why;
      if (progress) progress(p);
      continue;
    }
    if (rectifier) {
      rectifier->rectify(frame.left, frame.right, &left, &right);
    } else {
      left = frame.left;
      right = frame.right;
    }
    if (st->conversion.empty()) st->conversion = frame.conversion;
    session.detectPair(left, right, &dl, &dr);
    session.setFrameTimestamp(frame.timestamp_ns);
    if (!dl.empty() || !dr.empty()) ++st->frames_with_detections;
    FrameReport rep;
    if (!session.processFrame(frame.index, *frame.pose, left, right, dl, dr,
                              opt.on_report ? &rep : nullptr, why))
      return false;
    if (opt.on_report) opt.on_report(frame.index, *frame.pose, reader.hasPoses(), rep);
    ++st->frames;
    const double s = since(t0);
    if (progress && (s - last_progress >= 0.5 || reader.position() == reader.size())) {
      last_progress = s;
      p.mean_trace = session.meanTrace();
      p.mean_error_m = session.meanError();
      p.fps = st->frames / std::max(s, 1e-9);
      progress(p);
    }
  }
}

/// replay's fields of summary.json: the sequence, its rig and how its frames went.
nlohmann::json replaySummary(const ReplayOptions& opt, const SequenceReader& reader,
                             const StereoRig& rig, const ReplayStats& st) {
  std::vector<std::string> warnings = reader.warnings();
  if (!reader.hasPoses()) warnings.push_back(noPosesWarning(opt.sequence_dir));
  nlohmann::json extra{{"sequence", opt.sequence_dir},
                       {"layout", reader.layout() == SequenceLayout::Asl      ? "asl"
                                  : reader.layout() == SequenceLayout::RosBag ? "rosbag"
                                                                              : "design"},
                       {"frames_in_sequence", reader.size()},
                       {"frames_skipped", st.skipped},
                       {"rectified", st.rectified},
                       {"rig",
                        {{"focal_px", rig.focal_px},
                         {"cx", rig.cx},
                         {"cy", rig.cy},
                         {"baseline_m", rig.baseline_m},
                         {"format", reader.rigInfo().format},
                         {"files", reader.rigInfo().files},
                         {"warnings", reader.rigInfo().warnings}}},
                       {"stopped_early", st.stopped},
                       {"frames_with_detections", st.frames_with_detections},
                       {"warnings", warnings},
                       {"frames_per_second", st.wall_s > 0 ? st.frames / st.wall_s : 0.0}};
  if (!st.conversion.empty()) extra["image_conversion"] = st.conversion;
  return extra;
}

}  // namespace

std::string noPosesWarning(const std::string& sequence) {
  return sequence +
         " has no poses (no poses.csv, no poses topic): every frame is taken from the origin, as "
         "a rig that never moves; if it moved, the fused estimates are wrong (--bundle estimates "
         "the trajectory from the tags)";
}

bool replaySequence(const ReplayOptions& opt, const ProgressFn& progress,
                    const std::atomic<bool>* stop, ReplayStats* stats, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  const auto t0 = Clock::now();
  auto reader = SequenceReader::open(opt.sequence_dir, opt.rig_path, opt.bag, why);
  if (!reader) return false;
  SessionOptions so = opt.session;
  std::optional<Rectifier> rectifier;
  if (!replayRig(*reader, &so.rig, &rectifier, why)) return false;
  // Before the detectors are created: a rig image below the detector's minimum (after
  // decimation) or above the frame limit is refused here, not met frame by frame.
  if (!checkFrameSize(so.rig, so.detector, why)) {
    *why = reader->rigInfo().files.empty() ? *why : reader->rigInfo().files.front() + ": " + *why;
    return false;
  }
  replayTruth(*reader, &so);
  if (!resolveReplayShared(opt.shared, opt.sequence_dir, opt.rig_path, *reader, &so, why))
    return false;
  so.recommend_columns = true;
  so.timestamp_column = true;
  auto session = Session::create(so, why);
  if (!session) return false;
  ReplayStats st;
  st.rectified = rectifier.has_value();
  std::vector<std::string> warnings = reader->warnings();
  if (!reader->hasPoses()) warnings.push_back(noPosesWarning(opt.sequence_dir));
  for (const std::string& w : warnings) {
    ReplayProgress p;
    p.warning = w;
    if (progress) progress(p);
  }
  bool ok = replayFrames(opt, *reader, rectifier, *session, progress, stop, t0, &st, why);
  st.wall_s = since(t0);
  st.targets_localized = static_cast<int>(session->estimates().size());
  st.rejections = session->rejectionsWithFusion();
  nlohmann::json extra = replaySummary(opt, *reader, so.rig, st);
  if (ok && opt.before_summary) ok = opt.before_summary(so, &extra, why);
  ok = endSession(*session, extra, ok, why);
  if (stats) *stats = st;
  return ok;
}

}  // namespace nbv
