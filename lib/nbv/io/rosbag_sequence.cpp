#include "nbv/io/rosbag_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "nbv/io/sequence.hpp"

#if NBV_WITH_ROSBAG
#include <geometry_msgs/PoseStamped.h>
#include <geometry_msgs/PoseWithCovarianceStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>
#endif

namespace nbv {
namespace {
namespace fs = std::filesystem;

[[maybe_unused]] std::string notBuilt() {
  return std::string("nbv was built without ROS 1 bag support: install Debian's ") +
         kRosbagPackages + " and configure nbv again (NBV_WITH_ROSBAG)";
}

}  // namespace

std::string bagCompanion(const std::string& bag_path, const std::string& suffix) {
  fs::path p(bag_path);
  if (p.extension() == ".bag") p.replace_extension();
  return p.string() + suffix;
}

bool looksLikeRosBag(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  if (fs::path(path).extension() == ".bag") return true;
  char head[13] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(head, 12);
  return in.gcount() == 12 && std::memcmp(head, "#ROSBAG V2.0", 12) == 0;
}

#if !NBV_WITH_ROSBAG

bool rosbagSupported() {
  return false;
}

std::vector<std::string> bagImageTopics(const std::string& path, std::string* why) {
  if (why) *why = path + ": " + notBuilt();
  return {};
}

struct BagWriter::Impl {};
BagWriter::~BagWriter() = default;
std::unique_ptr<BagWriter> BagWriter::create(const std::string& path, std::string* why) {
  if (why) *why = path + ": " + notBuilt();
  return nullptr;
}
bool BagWriter::writeImage(const std::string&, std::int64_t, const std::string&, const cv::Mat&,
                           const std::string&, std::string* why) {
  if (why) *why = notBuilt();
  return false;
}
bool BagWriter::writeCompressedImage(const std::string&, std::int64_t, const std::string&,
                                     const cv::Mat&, const std::string&, std::string* why) {
  if (why) *why = notBuilt();
  return false;
}
bool BagWriter::writeCameraInfo(const std::string&, std::int64_t, const std::string&,
                                const CameraInfoValues&, std::string* why) {
  if (why) *why = notBuilt();
  return false;
}
bool BagWriter::writePoseWithCovariance(const std::string&, std::int64_t, const std::string&,
                                        const double*, const double*, std::string* why) {
  if (why) *why = notBuilt();
  return false;
}
bool BagWriter::writePose(const std::string&, BagPoseKind, std::int64_t, const std::string&,
                          const std::string&, double, double, double, std::string* why) {
  if (why) *why = notBuilt();
  return false;
}
bool BagWriter::close(std::string* why) {
  if (why) *why = notBuilt();
  return false;
}

struct SequenceReader::Bag {};

std::unique_ptr<SequenceReader> SequenceReader::openRosBag(const std::string& path,
                                                           const std::string&, const BagOptions&,
                                                           std::string* why) {
  if (why) *why = path + ": a ROS 1 bag, but " + notBuilt();
  return nullptr;
}

ReadStatus SequenceReader::nextFromBag(std::size_t, SequenceFrame*, std::string* why) {
  if (why) *why = notBuilt();
  return ReadStatus::End;
}

#else  // NBV_WITH_ROSBAG

namespace {

constexpr const char* kImageType = "sensor_msgs/Image";
constexpr const char* kCompressedType = "sensor_msgs/CompressedImage";

/// The most a bag's chunk may hold once decompressed (rosbag writes 768 KiB chunks).
constexpr std::uint64_t kMaxBagChunkBytes = 256ull << 20;

std::uint32_t le32(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}
std::uint64_t le64(const std::string& b, std::size_t at) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
  return v;
}

/// The most a record's header may hold (rosbag's are well under a kilobyte).
constexpr std::size_t kMaxBagHeaderBytes = 1u << 20;

/// n bytes of the file at `at` (n small: headers, lengths, indexes).
bool readBytes(std::ifstream& in, std::size_t at, std::size_t n, std::string* out) {
  out->assign(n, '\0');
  in.clear();
  in.seekg(static_cast<std::streamoff>(at));
  return static_cast<bool>(in.read(out->data(), static_cast<std::streamsize>(n)));
}

/// A record of the ROS bag 2.0 format: header_len, header (fields len, name=value), data_len,
/// data; begin is the offset of header_len.
struct BagRecord {
  std::size_t begin = 0, data = 0, data_len = 0;
  std::map<std::string, std::string> fields;
};

/// The records of the file's bytes [from, to), each within it (headers read, data skipped);
/// false with *why naming the offset otherwise.
bool bagRecords(std::ifstream& in, std::size_t from, std::size_t to, std::vector<BagRecord>* out,
                std::string* why) {
  std::string len, header;
  for (std::size_t at = from; at < to;) {
    BagRecord r;
    r.begin = at;
    if (to - at < 4 || !readBytes(in, at, 4, &len) || le32(len, 0) > to - at - 4 ||
        le32(len, 0) > kMaxBagHeaderBytes || !readBytes(in, at + 4, le32(len, 0), &header)) {
      *why = "a record at byte " + std::to_string(at) + " runs past its end";
      return false;
    }
    const std::size_t after_header = at + 4 + header.size();
    if (to - after_header < 4 || !readBytes(in, after_header, 4, &len) ||
        le32(len, 0) > to - after_header - 4) {
      *why = "the data of the record at byte " + std::to_string(at) + " runs past its end";
      return false;
    }
    r.data = after_header + 4;
    r.data_len = le32(len, 0);
    for (std::size_t f = 0; f < header.size();) {
      if (header.size() - f < 4 || le32(header, f) > header.size() - f - 4) {
        *why = "a header field of the record at byte " + std::to_string(at) + " runs past it";
        return false;
      }
      const std::string field = header.substr(f + 4, le32(header, f));
      const auto eq = field.find('=');
      if (eq != std::string::npos) r.fields[field.substr(0, eq)] = field.substr(eq + 1);
      f += 4 + field.size();
    }
    at = r.data + r.data_len;
    out->push_back(std::move(r));
  }
  return true;
}

/// Every length and offset the bag library will follow, checked against the file before it
/// reads them (a corrupt bag could otherwise make it allocate gigabytes): records tile the file;
/// the index position, each chunk position and each message offset of an index land on a record;
/// uncompressed chunks tile themselves; a chunk holds at most kMaxBagChunkBytes.
bool checkBagStructure(const std::string& path, std::string* why) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) {
    *why = "cannot be read";
    return false;
  }
  const auto size = static_cast<std::size_t>(in.tellg());
  const std::string magic = "#ROSBAG V2.0\n";
  std::string head;
  if (size < magic.size() || !readBytes(in, 0, magic.size(), &head) || head != magic) {
    *why = "not a ROS bag of version 2.0";
    return false;
  }
  std::vector<BagRecord> top;
  if (!bagRecords(in, magic.size(), size, &top, why)) return false;
  std::map<std::uint64_t, const BagRecord*> at;
  for (const BagRecord& r : top) at[r.begin] = &r;
  auto field64 = [](const BagRecord& r, const char* name, std::uint64_t* v) {
    const auto it = r.fields.find(name);
    if (it == r.fields.end() || it->second.size() != 8) return false;
    *v = le64(it->second, 0);
    return true;
  };
  const BagRecord* chunk = nullptr;
  std::vector<BagRecord> inner;
  std::map<std::uint64_t, bool> inner_at;
  for (const BagRecord& r : top) {
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1) continue;
    const char code = op->second[0];
    std::uint64_t pos = 0;
    if (code == 0x03 && field64(r, "index_pos", &pos) && pos != 0 && !at.count(pos)) {
      *why = "its index position " + std::to_string(pos) + " is not a record";
      return false;
    }
    if (code == 0x06 && field64(r, "chunk_pos", &pos) && !at.count(pos)) {
      *why = "a chunk position " + std::to_string(pos) + " is not a record";
      return false;
    }
    if (code == 0x05) {  // a chunk
      chunk = &r;
      inner.clear();
      inner_at.clear();
      const auto chunk_size = r.fields.find("size");
      const auto comp = r.fields.find("compression");
      if (chunk_size == r.fields.end() || chunk_size->second.size() != 4 ||
          le32(chunk_size->second, 0) > kMaxBagChunkBytes) {
        *why = "a chunk at byte " + std::to_string(r.begin) + " has no size or one over 256 MiB";
        return false;
      }
      if (comp != r.fields.end() && comp->second == "none") {
        if (le32(chunk_size->second, 0) != r.data_len ||
            !bagRecords(in, r.data, r.data + r.data_len, &inner, why))
          return false;
        for (const BagRecord& m : inner) inner_at[m.begin - r.data] = true;
      }
    }
    if (code == 0x04 && chunk && !inner_at.empty()) {  // index data of the chunk before it
      const auto count = r.fields.find("count");
      if (count == r.fields.end() || count->second.size() != 4 ||
          static_cast<std::uint64_t>(le32(count->second, 0)) * 12 > r.data_len) {
        *why = "an index at byte " + std::to_string(r.begin) + " claims more entries than it has";
        return false;
      }
      std::string entries;
      if (!readBytes(in, r.data, 12 * static_cast<std::size_t>(le32(count->second, 0)), &entries)) {
        *why = "an index at byte " + std::to_string(r.begin) + " cannot be read";
        return false;
      }
      for (std::uint32_t k = 0; k < le32(count->second, 0); ++k)
        if (!inner_at.count(le32(entries, 12 * k + 8))) {
          *why = "an index at byte " + std::to_string(r.begin) + " points inside a message";
          return false;
        }
    }
  }
  return true;
}
constexpr const char* kCameraInfoType = "sensor_msgs/CameraInfo";

ros::Time rosTime(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<uint64_t>(std::max<std::int64_t>(ns, 0)));
  return t;
}

std::int64_t nanoseconds(const ros::Time& t) {
  return static_cast<std::int64_t>(t.toNSec());
}

// The messages of one topic of a bag, in record order, with their header stamps.
struct TopicMessages {
  std::string topic, type;
  std::vector<rosbag::MessageInstance> messages;
  std::vector<std::int64_t> stamps_ns;
};

// The image topics of an open bag: topic -> type (sensor_msgs/Image or CompressedImage) and count.
std::map<std::string, std::pair<std::string, int> > imageTopics(rosbag::Bag& bag) {
  std::map<std::string, std::pair<std::string, int> > topics;
  rosbag::View view(bag);
  for (const rosbag::ConnectionInfo* c : view.getConnections())
    if (c->datatype == kImageType || c->datatype == kCompressedType)
      topics[c->topic].first = c->datatype;
  for (auto& [topic, tc] : topics)
    tc.second = static_cast<int>(rosbag::View(bag, rosbag::TopicQuery(topic)).size());
  return topics;
}

std::string listTopics(const std::map<std::string, std::pair<std::string, int> >& topics) {
  std::string s;
  for (const auto& [topic, tc] : topics)
    s += (s.empty() ? "" : ", ") + topic + " (" + tc.first + ", " + std::to_string(tc.second) +
         " messages)";
  return s.empty() ? "none" : s;
}

// The usual names of a stereo pair's topics: a topic naming cam0 / left and its twin with cam1 /
// right in the same place.
std::vector<std::pair<std::string, std::string> > usualPairs(
    const std::map<std::string, std::pair<std::string, int> >& topics) {
  std::vector<std::pair<std::string, std::string> > pairs;
  for (const auto& [topic, tc] : topics)
    for (const auto& [a, b] : {std::pair<std::string, std::string>{"cam0", "cam1"},
                               {"left", "right"},
                               {"Left", "Right"}}) {
      const size_t at = topic.rfind(a);
      if (at == std::string::npos) continue;
      std::string twin = topic;
      twin.replace(at, a.size(), b);
      if (topics.count(twin)) pairs.emplace_back(topic, twin);
    }
  return pairs;
}

// The header stamp of an image message without decoding the image.
bool headerStamp(const rosbag::MessageInstance& m, std::int64_t* ns) {
  if (m.getDataType() == kImageType) {
    const auto im = m.instantiate<sensor_msgs::Image>();
    if (!im) return false;
    *ns = nanoseconds(im->header.stamp);
    return true;
  }
  const auto im = m.instantiate<sensor_msgs::CompressedImage>();
  if (!im) return false;
  *ns = nanoseconds(im->header.stamp);
  return true;
}

bool readTopic(rosbag::Bag& bag, const std::string& topic, TopicMessages* out, std::string* why) {
  out->topic = topic;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) {
    std::int64_t ns = 0;
    if (!headerStamp(m, &ns)) {
      if (why) *why = topic + ": a message is not a readable " + m.getDataType();
      return false;
    }
    out->type = m.getDataType();
    out->messages.push_back(m);
    out->stamps_ns.push_back(ns);
  }
  return true;
}

// OpenCV's demosaicing code of a ROS bayer encoding (ROS names the first two pixels of the first
// row, OpenCV the second and third pixels of the second row: cv_bridge's mapping).
int bayerToGray(const std::string& enc) {
  if (enc == "bayer_rggb8") return cv::COLOR_BayerBG2GRAY;
  if (enc == "bayer_bggr8") return cv::COLOR_BayerRG2GRAY;
  if (enc == "bayer_gbrg8") return cv::COLOR_BayerGR2GRAY;
  if (enc == "bayer_grbg8") return cv::COLOR_BayerGB2GRAY;
  return -1;
}

// The cv::Mat of a sensor_msgs/Image (copied out of the message); *note says what conversion the
// encoding needed. Empty with *why naming the problem.
cv::Mat imageOf(const sensor_msgs::Image& m, std::string* note, std::string* why) {
  const std::string& enc = m.encoding;
  int type = -1;
  if (enc == "mono8" || enc == "8UC1" || bayerToGray(enc) >= 0)
    type = CV_8UC1;
  else if (enc == "mono16" || enc == "16UC1")
    type = CV_16UC1;
  else if (enc == "bgr8" || enc == "rgb8" || enc == "8UC3")
    type = CV_8UC3;
  else if (enc == "bgra8" || enc == "rgba8" || enc == "8UC4")
    type = CV_8UC4;
  if (type < 0) {
    *why = "encoding '" + enc +
           "' is not supported (mono8, mono16, bgr8, rgb8, bgra8, rgba8, bayer_rggb8, "
           "bayer_bggr8, bayer_gbrg8, bayer_grbg8)";
    return {};
  }
  const std::size_t row = static_cast<std::size_t>(m.width) * CV_ELEM_SIZE(type);
  if (m.width == 0 || m.height == 0 || m.width > static_cast<uint32_t>(kMaxImageSide) ||
      m.height > static_cast<uint32_t>(kMaxImageSide) ||
      static_cast<long long>(m.width) * m.height > kMaxFramePixels) {
    *why = "image of " + std::to_string(m.width) + "x" + std::to_string(m.height) +
           " px is empty or over the limit";
    return {};
  }
  if (m.step < row || m.data.size() < static_cast<std::size_t>(m.step) * m.height) {
    *why = "image data holds " + std::to_string(m.data.size()) + " bytes, less than " +
           std::to_string(m.height) + " rows of step " + std::to_string(m.step) + " (" +
           std::to_string(row) + " bytes of pixels each)";
    return {};
  }
  cv::Mat out = cv::Mat(static_cast<int>(m.height), static_cast<int>(m.width), type,
                        const_cast<uint8_t*>(m.data.data()), static_cast<std::size_t>(m.step))
                    .clone();
  if (type == CV_16UC1 && m.is_bigendian) {
    for (int y = 0; y < out.rows; ++y) {
      auto* p = out.ptr<uint16_t>(y);
      for (int x = 0; x < out.cols; ++x)
        p[x] = static_cast<uint16_t>(static_cast<uint16_t>(p[x] >> 8) |
                                     static_cast<uint16_t>(p[x] << 8));
    }
  }
  if (bayerToGray(enc) >= 0) {
    cv::Mat gray;
    cv::cvtColor(out, gray, bayerToGray(enc));
    *note = enc + " demosaiced to grey";
    return gray;
  }
  if (enc == "rgb8" || enc == "rgba8") {
    cv::Mat bgr;
    cv::cvtColor(out, bgr, enc == "rgb8" ? cv::COLOR_RGB2BGR : cv::COLOR_RGBA2BGRA);
    return bgr;
  }
  return out;
}

cv::Mat compressedOf(const sensor_msgs::CompressedImage& m, std::string* why) {
  if (m.data.empty()) {
    *why = "empty CompressedImage";
    return {};
  }
  cv::Mat out;
  try {
    out = cv::imdecode(m.data, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    *why = "CompressedImage (" + m.format + ") cannot be decoded: " + e.what();
    return {};
  }
  if (out.empty()) *why = "CompressedImage (" + m.format + ") cannot be decoded";
  return out;
}

// The CameraInfo beside an image topic: <namespace>/camera_info.
std::string cameraInfoTopic(const std::string& image_topic) {
  const size_t slash = image_topic.rfind('/');
  return (slash == std::string::npos ? std::string() : image_topic.substr(0, slash)) +
         "/camera_info";
}

bool firstCameraInfo(rosbag::Bag& bag, const std::string& topic, CameraInfoValues* out) {
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) {
    const auto ci = m.instantiate<sensor_msgs::CameraInfo>();
    if (!ci) continue;
    out->width = static_cast<int>(ci->width);
    out->height = static_cast<int>(ci->height);
    out->distortion_model = ci->distortion_model;
    out->D.assign(ci->D.begin(), ci->D.end());
    std::copy(ci->K.begin(), ci->K.end(), out->K);
    std::copy(ci->R.begin(), ci->R.end(), out->R);
    std::copy(ci->P.begin(), ci->P.end(), out->P);
    return true;
  }
  return false;
}

// nbv's Pose2 of a ROS pose: (x, y) and the yaw of the body's x axis (nbv's heading: the optical
// axis, counter-clockwise from the world x axis),
//   yaw = atan2(2 (w z + x y), 1 - 2 (y^2 + z^2))  (the quaternion's rotation about the world z).
Pose2 poseOf(const geometry_msgs::Point& p, const geometry_msgs::Quaternion& q) {
  const double yaw = std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
  Pose2 pose;
  pose.r = Vec2(p.x, p.y);
  pose.theta = yaw;
  return pose;
}

// The poses of a topic with their stamps, sorted by stamp; false with *why naming the topic.
bool readPoses(rosbag::Bag& bag, const std::string& topic, const std::string& child,
               std::vector<std::pair<std::int64_t, Pose2> >* out, std::string* why) {
  std::string type;
  rosbag::View conns(bag);
  std::string types;
  for (const rosbag::ConnectionInfo* c : conns.getConnections()) {
    if (c->topic == topic) type = c->datatype;
    if (c->datatype == "geometry_msgs/PoseStamped" || c->datatype == "nav_msgs/Odometry" ||
        c->datatype == "tf2_msgs/TFMessage")
      types += (types.empty() ? "" : ", ") + c->topic + " (" + c->datatype + ")";
  }
  if (type.empty()) {
    *why = "poses topic '" + topic +
           "' is not in the bag (pose topics: " + (types.empty() ? "none" : types) + ")";
    return false;
  }
  if (type == "tf2_msgs/TFMessage" && child.empty()) {
    *why = "poses topic '" + topic + "' is a tf2_msgs/TFMessage: give the child frame of the pose";
    return false;
  }
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) {
    if (type == "geometry_msgs/PoseStamped") {
      const auto p = m.instantiate<geometry_msgs::PoseStamped>();
      if (p)
        out->emplace_back(nanoseconds(p->header.stamp),
                          poseOf(p->pose.position, p->pose.orientation));
    } else if (type == "nav_msgs/Odometry") {
      const auto o = m.instantiate<nav_msgs::Odometry>();
      if (o)
        out->emplace_back(nanoseconds(o->header.stamp),
                          poseOf(o->pose.pose.position, o->pose.pose.orientation));
    } else if (type == "tf2_msgs/TFMessage") {
      const auto tf = m.instantiate<tf2_msgs::TFMessage>();
      if (!tf) continue;
      for (const auto& t : tf->transforms)
        if (t.child_frame_id == child) {
          geometry_msgs::Point p;
          p.x = t.transform.translation.x;
          p.y = t.transform.translation.y;
          p.z = t.transform.translation.z;
          out->emplace_back(nanoseconds(t.header.stamp), poseOf(p, t.transform.rotation));
        }
    } else {
      *why = "poses topic '" + topic + "' is a " + type +
             " (supported: geometry_msgs/PoseStamped, nav_msgs/Odometry, tf2_msgs/TFMessage)";
      return false;
    }
  }
  if (out->empty()) {
    *why = "poses topic '" + topic + "' holds no pose" +
           (type == "tf2_msgs/TFMessage" ? " of child frame '" + child + "'" : std::string());
    return false;
  }
  std::stable_sort(out->begin(), out->end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  return true;
}

// The pose at stamp t, linear between the two poses around it (the heading along the shorter
// arc): p = p0 + s (p1 - p0), s = (t - t0) / (t1 - t0). std::nullopt outside the poses' span.
std::optional<Pose2> poseAt(const std::vector<std::pair<std::int64_t, Pose2> >& poses,
                            std::int64_t t) {
  if (poses.empty() || t < poses.front().first || t > poses.back().first) return std::nullopt;
  auto hi = std::lower_bound(poses.begin(), poses.end(), t,
                             [](const auto& a, std::int64_t v) { return a.first < v; });
  if (hi->first == t) return hi->second;
  const auto lo = hi - 1;
  const double s = static_cast<double>(t - lo->first) / static_cast<double>(hi->first - lo->first);
  const Pose2& a = lo->second;
  const Pose2& b = hi->second;
  const double dth = std::remainder(b.theta - a.theta, 2.0 * 3.14159265358979323846);
  Pose2 pose;
  pose.r = a.r + s * (b.r - a.r);
  pose.theta = a.theta + s * dth;
  return pose;
}

}  // namespace

bool rosbagSupported() {
  return true;
}

struct SequenceReader::Bag {
  rosbag::Bag bag;
  TopicMessages left, right;
  std::vector<std::pair<std::int64_t, Pose2> > poses;  // sorted by stamp; empty: none
  std::vector<std::pair<int, int> > pairs;  // per entry: message index in left / right, or -1
};

std::vector<std::string> bagImageTopics(const std::string& path, std::string* why) {
  try {
    if (std::string bad; !checkBagStructure(path, &bad)) {
      if (why) *why = path + ": not a readable ROS 1 bag: " + bad;
      return {};
    }
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    std::vector<std::string> out;
    for (const auto& [topic, tc] : imageTopics(bag))
      out.push_back(topic + " (" + tc.first + ", " + std::to_string(tc.second) + " messages)");
    return out;
  } catch (const std::exception& e) {
    if (why) *why = path + ": not a readable ROS 1 bag: " + e.what();
    return {};
  }
}

std::unique_ptr<SequenceReader> SequenceReader::openRosBag(const std::string& path,
                                                           const std::string& rig_path,
                                                           const BagOptions& options,
                                                           std::string* why) {
  auto fail = [&](const std::string& what) -> std::unique_ptr<SequenceReader> {
    if (why) *why = path + ": " + what;
    return nullptr;
  };
  std::unique_ptr<SequenceReader> seq(new SequenceReader());
  seq->dir_ = path;
  seq->layout_ = SequenceLayout::RosBag;
  auto b = std::make_shared<Bag>();
  if (std::string bad; !checkBagStructure(path, &bad))
    return fail("not a readable ROS 1 bag: " + bad);
  try {
    b->bag.open(path, rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    return fail(std::string("not a readable ROS 1 bag (truncated, or not reindexed after a crash: "
                            "`rosbag reindex` repairs that): ") +
                e.what());
  }
  try {
    const auto topics = imageTopics(b->bag);
    std::string left = options.left_topic, right = options.right_topic;
    for (const auto& [which, topic] :
         {std::pair<std::string, std::string>{"left", left}, {"right", right}})
      if (!topic.empty() && !topics.count(topic))
        return fail(which + " image topic '" + topic +
                    "' is not an image topic of the bag (image topics: " + listTopics(topics) +
                    ")");
    if (left.empty() || right.empty()) {
      const auto pairs = usualPairs(topics);
      std::vector<std::pair<std::string, std::string> > fitting;
      for (const auto& p : pairs)
        if ((left.empty() || p.first == left) && (right.empty() || p.second == right))
          fitting.push_back(p);
      if (fitting.size() != 1)
        return fail(std::string(fitting.empty() ? "no" : "more than one") +
                    " pair of image topics by the usual names (cam0/cam1, left/right); give the "
                    "left and right image topics (image topics: " +
                    listTopics(topics) + ")");
      left = fitting[0].first;
      right = fitting[0].second;
    }
    for (const auto& [which, topic] :
         {std::pair<std::string, std::string>{"left", left}, {"right", right}})
      if (!topics.count(topic))
        return fail(which + " image topic '" + topic +
                    "' is not an image topic of the bag (image topics: " + listTopics(topics) +
                    ")");
    if (left == right) return fail("the left and right image topics are the same, '" + left + "'");
    std::string bad;
    if (!readTopic(b->bag, left, &b->left, &bad) || !readTopic(b->bag, right, &b->right, &bad))
      return fail(bad);
    // Pairs by nearest header stamp within the tolerance, in stamp order.
    const auto tol = static_cast<std::int64_t>(std::llround(options.pair_tolerance_s * 1e9));
    std::vector<std::pair<std::int64_t, int> > ls, rs;
    for (size_t i = 0; i < b->left.stamps_ns.size(); ++i)
      ls.emplace_back(b->left.stamps_ns[i], static_cast<int>(i));
    for (size_t i = 0; i < b->right.stamps_ns.size(); ++i)
      rs.emplace_back(b->right.stamps_ns[i], static_cast<int>(i));
    std::sort(ls.begin(), ls.end());
    std::sort(rs.begin(), rs.end());
    std::vector<std::pair<std::int64_t, std::pair<int, int> > > frames;
    std::vector<bool> right_used(rs.size(), false);
    size_t j = 0;
    for (const auto& [t, li] : ls) {
      while (j < rs.size() && rs[j].first < t - tol) {
        if (!right_used[j]) frames.push_back({rs[j].first, {-1, rs[j].second}});
        ++j;
      }
      // The nearest unused right image in [t - tol, t + tol].
      int best = -1;
      for (size_t k = j; k < rs.size() && rs[k].first <= t + tol; ++k)
        if (!right_used[k] && (best < 0 || std::llabs(rs[k].first - t) <
                                               std::llabs(rs[static_cast<size_t>(best)].first - t)))
          best = static_cast<int>(k);
      if (best >= 0) right_used[static_cast<size_t>(best)] = true;
      frames.push_back({t, {li, best >= 0 ? rs[static_cast<size_t>(best)].second : -1}});
    }
    for (; j < rs.size(); ++j)
      if (!right_used[j]) frames.push_back({rs[j].first, {-1, rs[j].second}});
    std::stable_sort(frames.begin(), frames.end(),
                     [](const auto& a, const auto& c) { return a.first < c.first; });
    int k = 0;
    for (const auto& [t, lr] : frames) {
      Entry e;
      e.index = k++;
      e.timestamp_ns = t;
      e.timestamp_s = static_cast<double>(t) * 1e-9;
      if (lr.first >= 0) e.left = left + " @ " + std::to_string(t);
      if (lr.second >= 0)
        e.right =
            right + " @ " + std::to_string(b->right.stamps_ns[static_cast<size_t>(lr.second)]);
      seq->entries_.push_back(e);
      b->pairs.push_back(lr);
    }
    if (seq->entries_.empty()) return fail("no images on " + left + " and " + right);
    std::string poses_topic = options.poses_topic;
    if (poses_topic.empty()) {
      rosbag::View conns(b->bag);
      for (const rosbag::ConnectionInfo* c : conns.getConnections())
        if (c->topic == kRigPoseTopic && c->datatype == "geometry_msgs/PoseStamped")
          poses_topic = kRigPoseTopic;
    }
    if (!poses_topic.empty()) {
      if (!readPoses(b->bag, poses_topic, options.poses_frame, &b->poses, &bad)) return fail(bad);
      seq->has_poses_ = true;
    }
    // Ground truth beside the bag: RUN.targets.csv.
    const std::string targets = bagCompanion(path, ".targets.csv");
    std::error_code ec;
    if (fs::exists(targets, ec)) {
      auto t = readTargetsCsv(targets, why, &seq->warnings_);
      if (!t) return nullptr;
      seq->targets_ = std::move(*t);
    }
    // The rig: the given file, else the CameraInfo beside each image topic.
    if (!rig_path.empty()) {
      RigReadOptions o;
      Bag* raw = b.get();
      o.image_size = [raw]() -> std::optional<cv::Size> {
        for (const auto& m : raw->left.messages) {
          if (m.getDataType() == kImageType) {
            const auto im = m.instantiate<sensor_msgs::Image>();
            if (im) return cv::Size(static_cast<int>(im->width), static_cast<int>(im->height));
          } else {
            const auto im = m.instantiate<sensor_msgs::CompressedImage>();
            std::string ignored;
            if (im) {
              const cv::Mat d = compressedOf(*im, &ignored);
              if (!d.empty()) return d.size();
            }
          }
        }
        return std::nullopt;
      };
      auto rig = readRig(rig_path, o, &seq->rig_info_, why);
      if (!rig) return nullptr;
      seq->rig_ = *rig;
    } else {
      const std::string li = cameraInfoTopic(left), ri = cameraInfoTopic(right);
      CameraInfoValues lc, rc;
      const bool have_l = firstCameraInfo(b->bag, li, &lc),
                 have_r = firstCameraInfo(b->bag, ri, &rc);
      if (!have_l || !have_r) {
        std::string infos;
        rosbag::View view(b->bag);
        for (const rosbag::ConnectionInfo* c : view.getConnections())
          if (c->datatype == kCameraInfoType) infos += (infos.empty() ? "" : ", ") + c->topic;
        return fail("no rig: no sensor_msgs/CameraInfo on " + (have_l ? ri : li) +
                    " (CameraInfo topics: " + (infos.empty() ? "none" : infos) +
                    "); give a rig file");
      }
      auto rig = rigFromCameraInfo(lc, rc, {path + " " + li, path + " " + ri}, RigReadOptions{},
                                   &seq->rig_info_, why);
      if (!rig) return nullptr;
      seq->rig_ = *rig;
    }
  } catch (const std::exception& e) {
    return fail(std::string("cannot read the bag (truncated?): ") + e.what());
  }
  seq->bag_ = b;
  return seq;
}

ReadStatus SequenceReader::nextFromBag(std::size_t entry, SequenceFrame* out, std::string* why) {
  const Entry& e = entries_[entry];
  const auto [li, ri] = bag_->pairs[entry];
  startFrame(e, out);
  auto skip = [&](const std::string& what) {
    if (why) *why = dir_ + ": " + what;
    return ReadStatus::Skipped;
  };
  if (li < 0 || ri < 0)
    return skip(out->name + ": " + (li >= 0 ? "left" : "right") + " image without a " +
                (li >= 0 ? "right" : "left") + " image within the pairing tolerance of its stamp");
  cv::Mat images[2];
  std::string notes[2];
  const TopicMessages* topics[2] = {&bag_->left, &bag_->right};
  const int index[2] = {li, ri};
  for (int i = 0; i < 2; ++i) {
    const rosbag::MessageInstance& m = topics[i]->messages[static_cast<size_t>(index[i])];
    std::string bad;
    try {
      if (m.getDataType() == kImageType) {
        const auto im = m.instantiate<sensor_msgs::Image>();
        if (im) images[i] = imageOf(*im, &notes[i], &bad);
      } else {
        const auto im = m.instantiate<sensor_msgs::CompressedImage>();
        if (im) images[i] = compressedOf(*im, &bad);
      }
    } catch (const std::exception& ex) {
      bad = std::string("cannot read the message (truncated bag?): ") + ex.what();
    }
    const std::string name = i == 0 ? e.left : e.right;
    if (images[i].empty()) return skip(name + ": " + (bad.empty() ? "unreadable message" : bad));
  }
  if (images[0].size() != images[1].size())
    return skip(e.left + " and " + e.right + " differ in size");
  if (images[0].cols != rig_.rig.image_width || images[0].rows != rig_.rig.image_height)
    return skip(e.left + " is " + std::to_string(images[0].cols) + "x" +
                std::to_string(images[0].rows) + " but the rig says " +
                std::to_string(rig_.rig.image_width) + "x" + std::to_string(rig_.rig.image_height));
  std::string note, right_note;
  auto left8 = toGray8(images[0], &note);
  if (!left8) return skip(e.left + ": " + note);
  auto right8 = toGray8(images[1], &right_note);
  if (!right8) return skip(e.right + ": " + right_note);
  if (has_poses_) {
    out->pose = e.timestamp_ns ? poseAt(bag_->poses, *e.timestamp_ns) : std::nullopt;
    if (!out->pose)
      return skip(e.left + ": no pose at its stamp (the poses on the poses topic span " +
                  std::to_string(bag_->poses.front().first) + " .. " +
                  std::to_string(bag_->poses.back().first) + " ns)");
  } else {
    out->pose = Pose2{};
  }
  out->left = std::move(*left8);
  out->right = std::move(*right8);
  out->conversion = !notes[0].empty() ? notes[0] : note;
  return ReadStatus::Ok;
}

struct BagWriter::Impl {
  rosbag::Bag bag;
  std::string path;
};

BagWriter::~BagWriter() {
  if (impl_) {
    try {
      impl_->bag.close();
    } catch (...) {
    }
  }
}

std::unique_ptr<BagWriter> BagWriter::create(const std::string& path, std::string* why) {
  std::unique_ptr<BagWriter> w(new BagWriter());
  w->impl_ = std::make_unique<Impl>();
  w->impl_->path = path;
  try {
    w->impl_->bag.open(path, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    if (why) *why = path + ": cannot create the bag: " + e.what();
    return nullptr;
  }
  return w;
}

namespace {
template <class Msg>
bool writeMessage(rosbag::Bag& bag, const std::string& path, const std::string& topic,
                  std::int64_t stamp_ns, const Msg& msg, std::string* why) {
  try {
    bag.write(topic, rosTime(stamp_ns), msg);
    return true;
  } catch (const std::exception& e) {
    if (why) *why = path + ": cannot write " + topic + ": " + e.what();
    return false;
  }
}
}  // namespace

bool BagWriter::writeImage(const std::string& topic, std::int64_t stamp_ns,
                           const std::string& frame_id, const cv::Mat& image,
                           const std::string& encoding, std::string* why) {
  int type = -1;
  if (encoding == "mono8" || encoding == "8UC1" || bayerToGray(encoding) >= 0)
    type = CV_8UC1;
  else if (encoding == "mono16" || encoding == "16UC1")
    type = CV_16UC1;
  else if (encoding == "bgr8" || encoding == "rgb8" || encoding == "8UC3")
    type = CV_8UC3;
  else if (encoding == "bgra8" || encoding == "rgba8" || encoding == "8UC4")
    type = CV_8UC4;
  if (type < 0 || image.type() != type) {
    if (why)
      *why = impl_->path + ": " + topic + ": the image's type does not fit encoding '" + encoding +
             "'";
    return false;
  }
  sensor_msgs::Image m;
  m.header.stamp = rosTime(stamp_ns);
  m.header.frame_id = frame_id;
  m.width = static_cast<uint32_t>(image.cols);
  m.height = static_cast<uint32_t>(image.rows);
  m.encoding = encoding;
  m.is_bigendian = 0;
  m.step = static_cast<uint32_t>(image.cols * static_cast<int>(image.elemSize()));
  m.data.resize(static_cast<size_t>(m.step) * m.height);
  for (int y = 0; y < image.rows; ++y)
    std::memcpy(m.data.data() + static_cast<size_t>(y) * m.step, image.ptr(y), m.step);
  return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
}

bool BagWriter::writeCompressedImage(const std::string& topic, std::int64_t stamp_ns,
                                     const std::string& frame_id, const cv::Mat& image,
                                     const std::string& format, std::string* why) {
  sensor_msgs::CompressedImage m;
  m.header.stamp = rosTime(stamp_ns);
  m.header.frame_id = frame_id;
  m.format = format;
  std::vector<uchar> bytes;
  if (!cv::imencode("." + format, image, bytes)) {
    if (why) *why = impl_->path + ": " + topic + ": cannot encode the image as " + format;
    return false;
  }
  m.data.assign(bytes.begin(), bytes.end());
  return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
}

bool BagWriter::writeCameraInfo(const std::string& topic, std::int64_t stamp_ns,
                                const std::string& frame_id, const CameraInfoValues& info,
                                std::string* why) {
  sensor_msgs::CameraInfo m;
  m.header.stamp = rosTime(stamp_ns);
  m.header.frame_id = frame_id;
  m.width = static_cast<uint32_t>(info.width);
  m.height = static_cast<uint32_t>(info.height);
  m.distortion_model = info.distortion_model;
  m.D.assign(info.D.begin(), info.D.end());
  std::copy(info.K, info.K + 9, m.K.begin());
  std::copy(info.R, info.R + 9, m.R.begin());
  std::copy(info.P, info.P + 12, m.P.begin());
  return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
}

bool BagWriter::writePoseWithCovariance(const std::string& topic, std::int64_t stamp_ns,
                                        const std::string& frame_id, const double position[3],
                                        const double covariance[36], std::string* why) {
  geometry_msgs::PoseWithCovarianceStamped m;
  m.header.stamp = rosTime(stamp_ns);
  m.header.frame_id = frame_id;
  m.pose.pose.position.x = position[0];
  m.pose.pose.position.y = position[1];
  m.pose.pose.position.z = position[2];
  m.pose.pose.orientation.w = 1.0;
  std::copy(covariance, covariance + 36, m.pose.covariance.begin());
  return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
}

bool BagWriter::writePose(const std::string& topic, BagPoseKind kind, std::int64_t stamp_ns,
                          const std::string& frame_id, const std::string& child, double x, double y,
                          double theta, std::string* why) {
  geometry_msgs::Pose pose;
  pose.position.x = x;
  pose.position.y = y;
  pose.orientation.w = std::cos(0.5 * theta);
  pose.orientation.z = std::sin(0.5 * theta);
  std_msgs::Header header;
  header.stamp = rosTime(stamp_ns);
  header.frame_id = frame_id;
  switch (kind) {
    case BagPoseKind::PoseStamped: {
      geometry_msgs::PoseStamped m;
      m.header = header;
      m.pose = pose;
      return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
    }
    case BagPoseKind::Odometry: {
      nav_msgs::Odometry m;
      m.header = header;
      m.child_frame_id = child;
      m.pose.pose = pose;
      return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
    }
    case BagPoseKind::Tf: {
      tf2_msgs::TFMessage m;
      geometry_msgs::TransformStamped t;
      t.header = header;
      t.child_frame_id = child;
      t.transform.translation.x = x;
      t.transform.translation.y = y;
      t.transform.rotation = pose.orientation;
      m.transforms.push_back(t);
      return writeMessage(impl_->bag, impl_->path, topic, stamp_ns, m, why);
    }
  }
  return false;
}

bool BagWriter::close(std::string* why) {
  try {
    impl_->bag.close();
    return true;
  } catch (const std::exception& e) {
    if (why) *why = impl_->path + ": cannot close the bag: " + e.what();
    return false;
  }
}

#endif  // NBV_WITH_ROSBAG

}  // namespace nbv
