#include "nbv/pipeline/replay.hpp"

#include <chrono>
#include <nlohmann/json.hpp>

#include "nbv/io/rectify.hpp"
#include "nbv/io/sequence.hpp"

namespace nbv {

bool replaySequence(const ReplayOptions& opt,
                    const std::function<void(const ReplayProgress&)>& progress,
                    const std::atomic<bool>* stop, ReplayStats* stats, std::string* why) {
  std::string local_why;
  if (!why) why = &local_why;
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto reader = SequenceReader::open(opt.sequence_dir, opt.rig_path, why);
  if (!reader) return false;
  SessionOptions so = opt.session;
  so.rig = reader->rig().rig;
  std::optional<Rectifier> rectifier;
  if (reader->rig().model && reader->rig().model->canRectify()) {
    rectifier = Rectifier::create(*reader->rig().model,
                                  cv::Size(so.rig.image_width, so.rig.image_height), why);
    if (!rectifier) return false;
    so.rig = rectifier->rectifiedRig();
  }
  so.truth.clear();
  so.known_ids.reset();
  if (reader->targets()) {
    std::vector<int> ids;
    for (const auto& [id, x] : *reader->targets()) {
      so.truth[id] = x;
      ids.push_back(id);
    }
    so.known_ids = ids;
  }
  so.recommend_columns = true;
  so.timestamp_column = true;
  auto session = Session::create(so, why);
  if (!session) return false;
  ReplayStats st;
  st.rectified = rectifier.has_value();
  for (const std::string& w : reader->warnings()) {
    ReplayProgress p;
    p.warning = w;
    if (progress) progress(p);
  }
  SequenceFrame frame;
  cv::Mat left, right;
  std::vector<TagDetection> dl, dr;
  bool ok = true;
  double last_progress = -1;
  for (;;) {
    if (stop && stop->load()) {
      st.stopped = true;
      break;
    }
    std::string frame_why;
    const ReadStatus status = reader->next(&frame, &frame_why);
    if (status == ReadStatus::End) break;
    ReplayProgress p{reader->position(), reader->size(), 0, 0, 0, {}, {}};
    if (status == ReadStatus::Skipped) {
      ++st.skipped;
      session->skipFrame(frame.index, frame_why);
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
    if (st.conversion.empty()) st.conversion = frame.conversion;
    session->detectPair(left, right, &dl, &dr);
    session->setFrameTimestamp(frame.timestamp_ns);
    if (!dl.empty() || !dr.empty()) ++st.frames_with_detections;
    if (!session->processFrame(frame.index, *frame.pose, left, right, dl, dr, nullptr, why)) {
      ok = false;
      break;
    }
    ++st.frames;
    const double s = elapsed();
    if (progress && (s - last_progress >= 0.5 || reader->position() == reader->size())) {
      last_progress = s;
      p.mean_trace = session->meanTrace();
      p.mean_error_m = session->meanError();
      p.fps = st.frames / std::max(s, 1e-9);
      progress(p);
    }
  }
  st.wall_s = elapsed();
  nlohmann::json extra{{"sequence", opt.sequence_dir},
                       {"layout", reader->layout() == SequenceLayout::Asl ? "asl" : "design"},
                       {"frames_in_sequence", reader->size()},
                       {"frames_skipped", st.skipped},
                       {"rectified", st.rectified},
                       {"rig",
                        {{"focal_px", so.rig.focal_px},
                         {"cx", so.rig.cx},
                         {"cy", so.rig.cy},
                         {"baseline_m", so.rig.baseline_m},
                         {"format", reader->rigInfo().format},
                         {"files", reader->rigInfo().files},
                         {"warnings", reader->rigInfo().warnings}}},
                       {"stopped_early", st.stopped},
                       {"frames_with_detections", st.frames_with_detections},
                       {"warnings", reader->warnings()},
                       {"frames_per_second", st.wall_s > 0 ? st.frames / st.wall_s : 0.0}};
  if (!st.conversion.empty()) extra["image_conversion"] = st.conversion;
  ok = endSession(*session, extra, ok, why);
  if (stats) *stats = st;
  return ok;
}

}  // namespace nbv
