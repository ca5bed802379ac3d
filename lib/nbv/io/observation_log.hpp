// The observation log observations.csv (lib/CONVENTIONS.md), one row per tag per frame:
//   frame,cam_x,cam_y,cam_theta,tag_id,u_left,u_right,x_left,x_right,est_x,est_y,cov_xx,cov_xy,
//   cov_yy,true_x,true_y
// u_* are the detected (or projected) continuous columns, x_* = quantize(u_*) - cx the quantized
// coordinates of eq. (1), est_* and cov_* the fused estimate and covariance (eq. 3-6) after this
// frame's update (all five empty when the target has no estimate yet: the driving fusion rejected
// every observation of it so far), true_* the ground truth (both empty when unknown). A log of a
// recorded sequence (nbv replay) has a 17th, last column timestamp_ns: the frame's recorded clock
// in nanoseconds (ASL data.csv, or times.csv), empty when the sequence has none. Doubles are
// written in their shortest round-trip form, so a log read back reproduces every value bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nbv/filter/target_estimate.hpp"
#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// The header line of observations.csv, exactly (without the newline).
extern const char* const kObservationLogHeader;
/// The optional last column: "timestamp_ns".
extern const char* const kObservationLogTimestampColumn;

struct ObservationRow {
  int frame = 0;
  Pose2 camera;  ///< cam_x, cam_y, cam_theta
  int tag_id = 0;
  double u_left = 0.0, u_right = 0.0;  ///< continuous columns, pixels
  double x_left = 0.0, x_right = 0.0;  ///< quantized coordinates of eq. (1), pixels
  /// est_x, est_y (global frame, metres) and cov_xx, cov_xy, cov_yy (symmetric; m^2): both
  /// present, or both std::nullopt when the target has no estimate after this frame (the driving
  /// fusion rejected every observation of it so far): never a zero standing for "none".
  std::optional<Vec2> estimate;
  std::optional<Mat2> covariance;
  std::optional<Vec2> truth;                 ///< true_x, true_y when known
  std::optional<std::int64_t> timestamp_ns;  ///< the frame's recorded clock, when known
  int line = 0;  ///< line of the file the row was read from (0 if not read)
};

/// A row from one frame's measurement of a tag and the estimate after fusing it (no estimate when
/// estimate.updates == 0: the fusion has not accepted any observation of the tag).
ObservationRow makeObservationRow(int frame, const Pose2& camera, int tag_id,
                                  const StereoMeasurement& measurement,
                                  const TargetEstimate& estimate,
                                  const std::optional<Vec2>& truth = std::nullopt);

/// Streaming writer: rows go to the file as they come; endFrame() flushes, so a killed run keeps
/// every completed frame.
class ObservationLogWriter {
 public:
  /// Creates (truncates) `path` and writes the header (with the timestamp_ns column when
  /// `timestamp_column`). nullptr with *why naming the file.
  static std::unique_ptr<ObservationLogWriter> create(const std::string& path, std::string* why,
                                                      bool timestamp_column = false);
  ~ObservationLogWriter();
  ObservationLogWriter(const ObservationLogWriter&) = delete;
  ObservationLogWriter& operator=(const ObservationLogWriter&) = delete;

  /// Appends one row. False (with *why) when a value is not finite (a log never holds NaN) or only
  /// one of estimate and covariance is given.
  bool append(const ObservationRow& row, std::string* why);
  /// Flushes the rows written so far; false with *why naming the file if writing failed.
  bool endFrame(std::string* why);
  /// append() every row, then endFrame().
  bool writeFrame(const std::vector<ObservationRow>& rows, std::string* why);

  std::size_t rowsWritten() const { return rows_; }

 private:
  ObservationLogWriter() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t rows_ = 0;
};

/// Streaming reader. The header must be exactly kObservationLogHeader, optionally followed by
/// ",timestamp_ns"; every row must have as many fields as the header (16 or 17) with finite numbers
/// (est_x .. cov_yy all five empty or all five numbers; true_x and true_y both empty or both
/// numbers). Errors name file:line and the column.
class ObservationLogReader {
 public:
  static std::unique_ptr<ObservationLogReader> open(const std::string& path, std::string* why);
  ~ObservationLogReader();
  ObservationLogReader(const ObservationLogReader&) = delete;
  ObservationLogReader& operator=(const ObservationLogReader&) = delete;

  /// Reads the next row into *row. Returns false at the end of the file (*why left empty) or on a
  /// malformed row (*why set: check it to tell the two apart).
  bool next(ObservationRow* row, std::string* why);
  /// After the end: non-empty when a last row without its line end was dropped (see
  /// csv::Reader::truncation).
  const std::string& truncation() const;

 private:
  ObservationLogReader() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads a whole log. std::nullopt with *why on the first malformed row.
/// A last row cut short (no line end) is dropped and reported in *warnings (when not null).
std::optional<std::vector<ObservationRow>> readObservationLog(
    const std::string& path, std::string* why, std::vector<std::string>* warnings = nullptr);

}  // namespace nbv
