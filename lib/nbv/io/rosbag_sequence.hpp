// ROS 1 bags as recorded stereo sequences, without a ROS install: Debian's rosbag_storage and
// message headers, compiled in when found (NBV_WITH_ROSBAG, cmake/rosbag.cmake). Without them
// every function here refuses with a message naming the packages to install.
//
// Read (SequenceReader::open on a .bag file, rosbag_sequence.cpp):
//   - images: sensor_msgs/Image (mono8, mono16, 8UC1, 16UC1, bgr8, rgb8, bgra8, rgba8, 8UC3, and
//     the bayer_rggb8 / bayer_bggr8 / bayer_gbrg8 / bayer_grbg8 mosaics, demosaiced to grey) and
//     sensor_msgs/CompressedImage (any format cv::imdecode reads: png, jpeg), on a left and a
//     right topic (BagOptions, else found by the usual names: /cam0 + /cam1, left + right);
//   - pairs: each left image with the right image of the nearest header stamp within
//     BagOptions::pair_tolerance_s (an image without a partner is reported and skipped); frames
//     numbered 0, 1, ... in stamp order, the left stamp being the frame's clock (timestamp_ns);
//   - the rig: the given rig file, else the sensor_msgs/CameraInfo beside each image topic
//     (<namespace>/camera_info), read as a ROS camera_info pair (rigFromCameraInfo);
//   - poses, when BagOptions::poses_topic names a geometry_msgs/PoseStamped, nav_msgs/Odometry
//     or tf2_msgs/TFMessage (/tf, the transform whose child_frame_id is poses_frame) topic: the
//     rig's body pose in a z-up world (REP 103: body x forward), nbv's Pose2 = (x, y, yaw of the
//     body's x axis), interpolated linearly (the yaw along the shorter arc) at each frame's stamp;
//     a frame outside the poses' time span is skipped. Without a poses topic the rig stays at the
//     origin.
// Written (BagWriter): the same messages, for tests and recordings.
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "nbv/io/foreign_rig.hpp"

namespace nbv {

/// The topic of the rig's poses in a bag nbv writes (nbv bag, nbv run --record RUN.bag): read by
/// default when BagOptions::poses_topic is empty and the bag has it.
inline constexpr char kRigPoseTopic[] = "/nbv/rig_pose";

/// A bag's companion files beside it, named after it: RUN.bag -> RUN.targets.csv (ground truth,
/// id,x,y; read by SequenceReader as a folder's targets.csv) and RUN.noise.yaml (the detector
/// noise model of its images, as a folder's noise.yaml).
std::string bagCompanion(const std::string& bag_path, const std::string& suffix);

/// True when nbv was built with the bag reader and writer.
bool rosbagSupported();
/// The Debian packages the bag support needs, for messages.
inline constexpr char kRosbagPackages[] =
    "librosbag-storage-dev libsensor-msgs-dev libgeometry-msgs-dev libnav-msgs-dev "
    "libtf2-msgs-dev";
/// True when `path` is a regular file that starts as a ROS 1 bag ("#ROSBAG V2.0") or is named
/// *.bag: SequenceReader::open reads it as a bag.
bool looksLikeRosBag(const std::string& path);

/// How to read a bag.
struct BagOptions {
  std::string left_topic, right_topic;  ///< "": found from the bag's connections
  /// Largest difference of header stamps between a left and a right image of one pair, seconds.
  double pair_tolerance_s = 0.001;
  /// The rig's poses: a PoseStamped, Odometry or TFMessage topic; "": kRigPoseTopic when the bag
  /// has it, else none (the origin).
  std::string poses_topic;
  /// TFMessage topics: the child_frame_id of the transform that is the rig's pose.
  std::string poses_frame;
};

/// A ROS pose message's kind, for BagWriter::writePose.
enum class BagPoseKind { PoseStamped, Odometry, Tf };

/// The image topics of a bag with their message type and count, for messages and `nbv replay`:
/// "/cam0/image_raw (sensor_msgs/Image, 120 messages)". Empty with *why when the bag cannot be
/// read.
std::vector<std::string> bagImageTopics(const std::string& path, std::string* why);

/// Writes a ROS 1 bag. Stamps are nanoseconds since the epoch (header.stamp and the record time).
class BagWriter {
 public:
  /// nullptr with *why when the file cannot be created or bags are not supported.
  static std::unique_ptr<BagWriter> create(const std::string& path, std::string* why);
  ~BagWriter();
  BagWriter(const BagWriter&) = delete;
  BagWriter& operator=(const BagWriter&) = delete;

  /// A sensor_msgs/Image with `encoding` (as listed above); the image's type must match it (mono8
  /// and bayer_*: CV_8UC1; mono16: CV_16UC1; bgr8 / rgb8: CV_8UC3, bytes written as they are;
  /// bgra8 / rgba8: CV_8UC4).
  bool writeImage(const std::string& topic, std::int64_t stamp_ns, const std::string& frame_id,
                  const cv::Mat& image, const std::string& encoding, std::string* why);
  /// A sensor_msgs/CompressedImage: the image encoded with cv::imencode as `format` (png, jpeg).
  bool writeCompressedImage(const std::string& topic, std::int64_t stamp_ns,
                            const std::string& frame_id, const cv::Mat& image,
                            const std::string& format, std::string* why);
  /// A sensor_msgs/CameraInfo.
  bool writeCameraInfo(const std::string& topic, std::int64_t stamp_ns, const std::string& frame_id,
                       const CameraInfoValues& info, std::string* why);
  /// A geometry_msgs/PoseWithCovarianceStamped: position (x, y, z), identity orientation and the
  /// row-major 6x6 covariance (x y z, then rotation about x y z).
  bool writePoseWithCovariance(const std::string& topic, std::int64_t stamp_ns,
                               const std::string& frame_id, const double position[3],
                               const double covariance[36], std::string* why);
  /// The rig's pose (x, y, heading theta about z; z = 0) as a geometry_msgs/PoseStamped, a
  /// nav_msgs/Odometry (child_frame_id `child`) or a tf2_msgs/TFMessage with one transform
  /// frame_id -> child.
  bool writePose(const std::string& topic, BagPoseKind kind, std::int64_t stamp_ns,
                 const std::string& frame_id, const std::string& child, double x, double y,
                 double theta, std::string* why);
  /// Writes the index and closes the file; false with *why when that fails.
  bool close(std::string* why);

 private:
  BagWriter() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nbv
