// ROS 1 bags written from nbv's data, through BagWriter (rosbag_sequence.hpp; refused naming the
// packages when nbv is built without bag support):
//   - a recorded sequence (any layout SequenceReader reads) as sensor_msgs/Image mono8 on
//     /cam0/image_raw and /cam1/image_raw with a sensor_msgs/CameraInfo per image on
//     /cam0/camera_info and /cam1/camera_info (the rig's raw K, D and its rectification R, P as
//     ROS's stereo calibration writes them), stamped with the sequence's clock, and the rig's
//     poses (poses.csv) as geometry_msgs/PoseStamped on /nbv/rig_pose;
//   - the tags' positions of a run or replay (its observations.csv) as
//     geometry_msgs/PoseWithCovarianceStamped on /nbv/tag_<id>.
#pragma once

#include <cstdint>
#include <string>

#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/rosbag_sequence.hpp"

namespace nbv {

class SequenceReader;

/// Stamps of a sequence without a clock: frame k at kSyntheticStampStartNs + k kSyntheticPeriodNs
/// (ROS time 0 is not a valid bag time).
constexpr std::int64_t kSyntheticStampStartNs = 1000000000LL;
constexpr std::int64_t kSyntheticPeriodNs = 50000000LL;

/// The CameraInfo of each camera of a rig: with the full model, K_i, D_i (plumb_bob for 5
/// coefficients or fewer, rational_polynomial for 8, equidistant for the fisheye model) and the
/// rectification R_i, P_i (OpenCV's = ROS's convention, pixel centres at integers); without it,
/// the rectified camera itself (K = [f 0 cx-0.5; 0 f cy-0.5; 0 0 1], D = 0, R = I, P_2's
/// Tx = -f b). False with *why when the model cannot be rectified.
bool cameraInfoOfRig(const RigFile& rig, CameraInfoValues* left, CameraInfoValues* right,
                     std::string* why);

/// Writes every usable frame of `reader` (from its current position) to the bag `out`; skipped
/// frames are counted in *skipped. False with *why naming the file otherwise.
bool writeSequenceBag(SequenceReader& reader, const std::string& out, int* frames, int* skipped,
                      std::string* why);

/// Writes observations.csv (nbv's log: frame, tag_id, est_x, est_y, cov_xx, cov_xy, cov_yy and
/// optionally timestamp_ns) as one PoseWithCovarianceStamped per row on /nbv/tag_<id>, frame_id
/// "nbv_world": position (est_x, est_y, 0), identity orientation, covariance rows x, y as
/// logged; z and the three rotations, which nbv does not estimate, have variance 1e6 (unknown).
/// Stamped with timestamp_ns, else the synthetic clock of the frame. False with *why otherwise.
bool writeTagsBag(const std::string& observations_csv, const std::string& out, int* poses,
                  std::string* why);

}  // namespace nbv
