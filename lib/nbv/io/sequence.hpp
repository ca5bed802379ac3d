// Recorded stereo sequences: streaming reader of nbv's own folder layout and of the EuRoC/ASL
// layout, a writer of nbv's own layout, and a converter between the two (for tests).
//
// nbv's own layout (lib/CONVENTIONS.md):
//   SEQ/rig.yaml, SEQ/left/NNNNNN.png, SEQ/right/NNNNNN.png (same numbers),
//   SEQ/poses.csv (optional, frame,x,y,theta), SEQ/targets.csv (optional ground truth, id,x,y),
//   SEQ/times.csv (optional, frame,timestamp_ns: the frames' clock).
// EuRoC/ASL layout:
//   SEQ/mav0/cam0/data/<t>.png with SEQ/mav0/cam0/data.csv ("#timestamp [ns],filename" rows),
//   SEQ/mav0/cam1/... the same for the right camera; left and right paired by equal timestamp.
//   The rig comes from the rig path given to open() (default SEQ/rig.yaml, else EuRoC's
//   SEQ/mav0/cam0/sensor.yaml + SEQ/mav0/cam1/sensor.yaml); SEQ/poses.csv and
//   SEQ/targets.csv as above, poses keyed by frame index (see SequenceFrame::index).
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "nbv/geometry/pose2.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/rosbag_sequence.hpp"

namespace nbv {

/// One stereo pair of a sequence.
struct SequenceFrame {
  /// Frame number. nbv layout: the number of the file name (000042.png -> 42). ASL layout: the
  /// position of the timestamp in the sorted union of both cameras' timestamps (0, 1, 2, ...).
  int index = 0;
  /// Where the frame came from, for messages: "left/000042.png" or "mav0/cam0/data/<t>.png".
  std::string name;
  /// ASL layout: the timestamp in seconds. nbv layout: times.csv's timestamp when the
  /// sequence has one, else the frame number.
  double timestamp_s = 0.0;
  /// The recorded clock: ASL data.csv's nanoseconds, or nbv's own layout's optional times.csv
  /// (frame,timestamp_ns). std::nullopt when the sequence has no clock.
  std::optional<std::int64_t> timestamp_ns;
  cv::Mat left, right;  ///< 8-bit grey (16-bit or colour files are converted, see toGray8)
  /// Non-empty when the stored images were not 8-bit grey: what toGray8 did.
  std::string conversion;
  /// Camera pose of this frame: from poses.csv, or the origin (0, 0, 0) when the sequence has no
  /// poses.csv. Always set for a frame returned with ReadStatus::Ok.
  std::optional<Pose2> pose;
};

/// Sequence layouts SequenceReader understands.
enum class SequenceLayout { Design, Asl, RosBag };

/// Result of SequenceReader::next().
enum class ReadStatus {
  Ok,       ///< *out holds the next pair
  Skipped,  ///< this frame is unusable (*why names the file); out->index and name are set
  End,      ///< no frames left
};

/// Streams a recorded sequence one pair at a time: memory does not grow with its length (only the
/// list of file names and the poses are held).
class SequenceReader {
 public:
  /// Opens the sequence folder `dir`; `rig_path` is any rig readRig takes (a file of a supported
  /// format, a pair "A,B", a folder); "" means dir/rig.yaml or, when the ASL layout has no
  /// rig.yaml, its mav0/cam{0,1}/sensor.yaml. A rig format without an image size (stereo_calib)
  /// takes the size of the first image. Fails (nullptr, *why
  /// naming the file and, for CSV files, the line) when the whole sequence is unusable: no such
  /// folder, a missing or bad rig file, neither layout present, no frames at all, a data.csv,
  /// poses.csv or targets.csv that cannot be parsed (malformed row, NaN, duplicate key).
  static std::unique_ptr<SequenceReader> open(const std::string& dir, const std::string& rig_path,
                                              std::string* why);
  /// As above; a ROS 1 bag (looksLikeRosBag) is read with `bag` (rosbag_sequence.hpp): its image
  /// topics, the pairing tolerance. Without bag support a bag is refused naming the packages.
  static std::unique_ptr<SequenceReader> open(const std::string& dir, const std::string& rig_path,
                                              const BagOptions& bag, std::string* why);
  ~SequenceReader();
  SequenceReader(const SequenceReader&) = delete;
  SequenceReader& operator=(const SequenceReader&) = delete;

  const RigFile& rig() const { return rig_; }
  /// What reading the rig found: its format, files and plausibility warnings.
  const RigReadInfo& rigInfo() const { return rig_info_; }
  const std::string& dir() const { return dir_; }
  SequenceLayout layout() const { return layout_; }
  /// Ground truth from targets.csv (id,x,y), if the sequence has one.
  const std::optional<std::vector<std::pair<int, Vec2>>>& targets() const { return targets_; }
  /// True when the sequence has a poses.csv (otherwise every pose is the origin).
  bool hasPoses() const { return has_poses_; }
  /// Number of frames, counting those that will be skipped (e.g. a left without its right).
  std::size_t size() const { return entries_.size(); }
  /// Frames returned so far (Ok or Skipped).
  std::size_t position() const { return next_; }

  /// Loads the next pair. A frame whose pair is incomplete (left without right or the reverse),
  /// whose PNG is unreadable or truncated, whose left and right sizes differ or differ from the
  /// rig, or which has no row in an existing poses.csv is Skipped with *why naming the file.
  ReadStatus next(SequenceFrame* out, std::string* why);

  /// One frame of the listing (filled by open(); no image is read before next()).
  struct Entry {
    int index = 0;
    double timestamp_s = 0.0;
    std::optional<std::int64_t> timestamp_ns;
    std::string left, right;  ///< paths relative to dir(); "" when that side is missing
  };
  /// The listing, sorted by index.
  const std::vector<Entry>& entries() const { return entries_; }
  /// The poses.csv row of a frame; std::nullopt when there is none (or no poses.csv).
  std::optional<Pose2> poseOf(int index) const;
  /// Problems open() worked around, each naming the file: a file in left/ or right/ that is not a
  /// frame (skipped), a last CSV row cut short (dropped).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  SequenceReader() = default;
  // The steps of open(): the frames of one layout, the rig, poses.csv and targets.csv.
  bool listDesign(std::string* why);
  bool listAsl(std::string* why);
  bool readSequenceRig(const std::string& rig_path, std::string* why);
  bool readGroundTruth(std::string* why);
  // A ROS 1 bag (rosbag_sequence.cpp): the listing, the rig and next()'s images.
  static std::unique_ptr<SequenceReader> openRosBag(const std::string& path,
                                                    const std::string& rig_path,
                                                    const BagOptions& options, std::string* why);
  ReadStatus nextFromBag(std::size_t entry, SequenceFrame* out, std::string* why);
  /// *out set to entry e's name, index and stamps, with no images, pose or conversion yet.
  static void startFrame(const Entry& e, SequenceFrame* out);
  struct Bag;
  std::shared_ptr<Bag> bag_;
  std::string dir_;
  RigFile rig_;
  RigReadInfo rig_info_;
  SequenceLayout layout_ = SequenceLayout::Design;
  std::optional<std::vector<std::pair<int, Vec2>>> targets_;
  bool has_poses_ = false;
  std::vector<Entry> entries_;
  std::vector<std::pair<int, Pose2>> poses_;  // sorted by frame
  std::vector<std::string> warnings_;
  std::size_t next_ = 0;
};

/// What a PNG's header (its IHDR chunk, the first 33 bytes of the file) says about the image.
struct PngHeader {
  int width = 0, height = 0;
  int bit_depth = 0;    ///< bits per sample: 1, 2, 4, 8 or 16
  int colour_type = 0;  ///< 0 grey, 2 RGB, 3 palette, 4 grey+alpha, 6 RGBA
  /// Samples per pixel once decoded (a palette decodes to 3 channels).
  int channels() const;
  /// Bytes of the decoded image: width x height x channels x (16-bit: 2, otherwise 1).
  long long decodedBytes() const;
};

/// Parses the first bytes of a PNG file (at least 33: signature + IHDR). Refuses (std::nullopt,
/// *why naming the problem, without the path) a bad signature, a missing IHDR, a zero size, a
/// bit depth or colour type that PNG does not define or a combination it forbids (16-bit
/// palette), and an image of more than kMaxImageSide px per side or kMaxFramePixels px: the
/// memory of a frame is bounded before anything is decoded.
std::optional<PngHeader> parsePngHeader(const unsigned char* bytes, std::size_t size,
                                        std::string* why);
/// parsePngHeader on the first 33 bytes of the file `path` (nothing else is read); *why =
/// "<path>: <problem>".
std::optional<PngHeader> readPngHeader(const std::string& path, std::string* why);

/// Reads a PNG strictly: the file must exist, start with the PNG signature and end with an IEND
/// chunk (so a file cut short by a killed writer is reported as truncated, not half-decoded),
/// and its header must pass parsePngHeader (at most kMaxFramePixels pixels, so a small file
/// cannot make the decoder allocate gigabytes).
/// std::nullopt with *why = "<path>: <problem>" otherwise. Flags as for cv::imdecode.
std::optional<cv::Mat> readPng(const std::string& path, std::string* why,
                               int flags = -1 /* cv::IMREAD_UNCHANGED */);

/// The 8-bit single-channel image the detector needs: 8-bit grey is returned as is (*note
/// empty); 16-bit is scaled by 255/65535 (rounded), colour (BGR, BGRA) converted to grey and
/// grey+alpha reduced to its grey channel, with *note saying what was done (e.g. "16-bit colour
/// converted to 8-bit grey"). std::nullopt with *note naming the type for other pixel types.
std::optional<cv::Mat> toGray8(const cv::Mat& image, std::string* note);

/// The physical range of the positions (metres, |x| and |y|) and headings (radians, |theta|) that
/// poses.csv and targets.csv may hold: a value outside is an error, not a result of 1e198 m.
constexpr double kMaxCoordinateM = 1e4;
constexpr double kMaxHeadingRad = 1e3;

/// poses.csv (frame,x,y,theta; header optional) and targets.csv (id,x,y; header optional).
/// Strict: every value finite and in range (kMaxCoordinateM, kMaxHeadingRad), no duplicate
/// frame / id; errors name file:line and column.
/// A UTF-8 byte-order mark is ignored; a last row cut short (no line end) is dropped and reported
/// in *warnings (when not null).
std::optional<std::vector<std::pair<int, Pose2>>> readPosesCsv(
    const std::string& path, std::string* why, std::vector<std::string>* warnings = nullptr);
std::optional<std::vector<std::pair<int, Vec2>>> readTargetsCsv(
    const std::string& path, std::string* why, std::vector<std::string>* warnings = nullptr);
/// times.csv (frame,timestamp_ns; header optional): strict as poses.csv.
std::optional<std::map<int, std::int64_t>> readTimesCsv(
    const std::string& path, std::string* why, std::vector<std::string>* warnings = nullptr);
bool writeTargetsCsv(const std::string& path, const std::vector<std::pair<int, Vec2>>& targets,
                     std::string* why);

/// Writes a sequence in nbv's own layout, frame by frame.
class SequenceWriter {
 public:
  /// Creates `dir` (and left/, right/) if needed, writes rig.yaml, targets.csv (when `targets`
  /// is not null) and the header of poses.csv. nullptr with *why on failure.
  static std::unique_ptr<SequenceWriter> create(const std::string& dir, const RigFile& rig,
                                                const std::vector<std::pair<int, Vec2>>* targets,
                                                std::string* why);
  ~SequenceWriter();
  SequenceWriter(const SequenceWriter&) = delete;
  SequenceWriter& operator=(const SequenceWriter&) = delete;

  /// Writes left/NNNNNN.png, right/NNNNNN.png (lossless PNG; each written to a temporary name and
  /// renamed, so a killed run never leaves a half-written image under a frame's name) and appends
  /// the pose to poses.csv, flushed. Frames must be >= 0, strictly increasing, at most 999999,
  /// and both images must have the rig's size. False with *why otherwise.
  bool write(int frame, const cv::Mat& left, const cv::Mat& right, const Pose2& pose,
             std::string* why);

  const std::string& dir() const { return dir_; }
  int framesWritten() const { return written_; }

 private:
  SequenceWriter() = default;
  std::string dir_;
  StereoRig rig_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int last_frame_ = -1;
  int written_ = 0;
};

/// Six-digit frame file name of nbv's own layout: 42 -> "000042.png".
std::string frameFileName(int frame);

}  // namespace nbv
