// ROS 1 bags as sequences (rosbag_sequence.hpp): bags written here with the same library
// (BagWriter, rosbag_storage) in every image encoding and as compressed images, stamps that do
// not pair, a missing topic, topics that cannot be told apart, a truncated bag, a bag without
// CameraInfo. Skipped when nbv is built without bag support (NBV_WITH_ROSBAG off), where a bag is
// refused naming the packages.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <opencv2/imgproc.hpp>

#include "io/io_test_util.hpp"
#include "io/rig_fixtures.hpp"
#include "nbv/io/rosbag_sequence.hpp"
#include "nbv/io/sequence.hpp"

namespace nbv {
namespace {

using test::TempDir;

constexpr int kW = 752, kH = 480;
const std::string kLeft = "/cam0/image_raw", kRight = "/cam1/image_raw";
constexpr std::int64_t kT0 = 1403636579763555584LL;  // a EuRoC-like clock, ns
constexpr std::int64_t kPeriod = 50000000LL;         // 20 Hz

// A grey test image: a gradient with a pattern, different per eye and frame.
cv::Mat grey(int eye, int frame) {
  cv::Mat g(kH, kW, CV_8UC1);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      g.at<uchar>(y, x) = static_cast<uchar>(
          (x + 2 * y + 37 * eye + 11 * frame + ((x / 16 + y / 16) % 2) * 60) % 256);
  return g;
}

// The EuRoC pair's camera_info (rig_fixtures' values: K, D, R, P of a cv::stereoRectify).
CameraInfoValues cameraInfo(int cam) {
  const auto e = test::eurocCv();
  CameraInfoValues c;
  c.width = kW;
  c.height = kH;
  c.distortion_model = "plumb_bob";
  const cv::Mat& K = cam == 0 ? e.K1 : e.K2;
  const cv::Mat& D = cam == 0 ? e.D1 : e.D2;
  const cv::Mat& R = cam == 0 ? e.R1 : e.R2;
  const cv::Mat& P = cam == 0 ? e.P1 : e.P2;
  for (int i = 0; i < 9; ++i)
    c.K[i] = K.at<double>(i / 3, i % 3), c.R[i] = R.at<double>(i / 3, i % 3);
  for (int i = 0; i < 12; ++i) c.P[i] = P.at<double>(i / 4, i % 4);
  for (int i = 0; i < 4; ++i) c.D.push_back(D.at<double>(i));
  c.D.push_back(0.0);
  return c;
}

// An image of `g` in `encoding` (what a camera driver would publish for that grey scene).
cv::Mat encode(const cv::Mat& g, const std::string& encoding) {
  cv::Mat out;
  if (encoding == "mono16") {
    g.convertTo(out, CV_16UC1, 257.0);
  } else if (encoding == "bgr8" || encoding == "rgb8") {
    cv::cvtColor(g, out, cv::COLOR_GRAY2BGR);
  } else if (encoding == "bgra8" || encoding == "rgba8") {
    cv::cvtColor(g, out, cv::COLOR_GRAY2BGRA);
  } else {
    out = g.clone();  // mono8, and a bayer mosaic of a grey scene is the scene itself
  }
  return out;
}

struct BagSpec {
  std::string encoding = "mono8";  // or "png" / "jpeg": CompressedImage
  std::vector<std::int64_t> left_stamps{kT0, kT0 + kPeriod, kT0 + 2 * kPeriod};
  std::vector<std::int64_t> right_stamps{kT0, kT0 + kPeriod, kT0 + 2 * kPeriod};
  bool camera_info = true;
  std::string left = kLeft, right = kRight;
};

void writeBag(const std::string& path, const BagSpec& s) {
  std::string why;
  auto w = BagWriter::create(path, &why);
  ASSERT_TRUE(w) << why;
  const bool compressed = s.encoding == "png" || s.encoding == "jpeg";
  if (s.camera_info) {
    for (int cam = 0; cam < 2; ++cam)
      ASSERT_TRUE(w->writeCameraInfo("/cam" + std::to_string(cam) + "/camera_info",
                                     s.left_stamps[0], "cam" + std::to_string(cam), cameraInfo(cam),
                                     &why))
          << why;
  }
  for (int eye = 0; eye < 2; ++eye) {
    const auto& stamps = eye == 0 ? s.left_stamps : s.right_stamps;
    for (size_t k = 0; k < stamps.size(); ++k) {
      const cv::Mat g = grey(eye, static_cast<int>(k));
      const std::string& topic = eye == 0 ? s.left : s.right;
      if (compressed)
        ASSERT_TRUE(w->writeCompressedImage(topic, stamps[k], "cam", g, s.encoding, &why)) << why;
      else
        ASSERT_TRUE(w->writeImage(topic, stamps[k], "cam", encode(g, s.encoding), s.encoding, &why))
            << why;
    }
  }
  ASSERT_TRUE(w->close(&why)) << why;
}

#define SKIP_WITHOUT_BAGS() \
  if (!rosbagSupported()) GTEST_SKIP() << "nbv built without ROS 1 bag support"

TEST(RosBagSequence, EveryEncodingReadsTheSameGreyImage) {
  SKIP_WITHOUT_BAGS();
  TempDir dir;
  for (const std::string enc : {"mono8", "mono16", "bgr8", "rgb8", "bgra8", "rgba8", "bayer_rggb8",
                                "bayer_bggr8", "bayer_gbrg8", "bayer_grbg8", "png", "jpeg"}) {
    BagSpec s;
    s.encoding = enc;
    const std::string path = dir / (enc + ".bag");
    writeBag(path, s);
    std::string why;
    auto seq = SequenceReader::open(path, "", &why);
    ASSERT_TRUE(seq) << enc << ": " << why;
    EXPECT_EQ(seq->layout(), SequenceLayout::RosBag);
    EXPECT_EQ(seq->size(), 3u);
    EXPECT_EQ(seq->rigInfo().format, "ROS CameraInfo pair (bag)");
    // The rig of the CameraInfo pair: EuRoC's rectification as given.
    const auto e = test::eurocCv();
    EXPECT_NEAR(seq->rig().rig.focal_px, e.P1.at<double>(0, 0), 1e-9) << enc;
    EXPECT_NEAR(seq->rig().rig.baseline_m, -e.P2.at<double>(0, 3) / e.P2.at<double>(0, 0), 1e-12);
    SequenceFrame f;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(seq->next(&f, &why), ReadStatus::Ok) << enc << ": " << why;
      EXPECT_EQ(f.index, k);
      ASSERT_TRUE(f.timestamp_ns);
      EXPECT_EQ(*f.timestamp_ns, kT0 + k * kPeriod);
      ASSERT_EQ(f.left.type(), CV_8UC1) << enc;
      ASSERT_EQ(f.left.size(), cv::Size(kW, kH));
      for (int eye = 0; eye < 2; ++eye) {
        const cv::Mat& got = eye == 0 ? f.left : f.right;
        const double max_diff = cv::norm(got, grey(eye, k), cv::NORM_INF);
        const double mean_diff = cv::norm(got, grey(eye, k), cv::NORM_L1) / (kW * kH);
        if (enc.rfind("bayer", 0) == 0) {
          EXPECT_LT(mean_diff, 12.0) << enc;  // demosaiced: neighbours interpolated
          EXPECT_NE(f.conversion.find("demosaiced"), std::string::npos) << enc;
        } else if (enc == "jpeg") {
          EXPECT_LT(mean_diff, 3.0) << enc;  // lossy
        } else {
          EXPECT_EQ(max_diff, 0.0) << enc << " eye " << eye;
        }
      }
    }
    EXPECT_EQ(seq->next(&f, &why), ReadStatus::End);
  }
}

TEST(RosBagSequence, StampsThatDoNotPairAreReportedAndSkipped) {
  SKIP_WITHOUT_BAGS();
  TempDir dir;
  BagSpec s;
  // Frame 1's right image 30 ms late (beyond the 1 ms tolerance); frame 2's 0.4 ms late (paired).
  s.right_stamps = {kT0, kT0 + kPeriod + 30000000LL, kT0 + 2 * kPeriod + 400000LL};
  writeBag(dir / "run.bag", s);
  std::string why;
  auto seq = SequenceReader::open(dir / "run.bag", "", &why);
  ASSERT_TRUE(seq) << why;
  ASSERT_EQ(seq->size(), 4u);  // pair, left alone, right alone, pair
  SequenceFrame f;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_NE(why.find("left image without a right image within the pairing tolerance"),
            std::string::npos)
      << why;
  EXPECT_NE(why.find(kLeft), std::string::npos) << why;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_NE(why.find("right image without a left image"), std::string::npos) << why;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
  EXPECT_EQ(*f.timestamp_ns, kT0 + 2 * kPeriod);
  EXPECT_EQ(cv::norm(f.right, grey(1, 2), cv::NORM_INF), 0.0);
  // A wider tolerance pairs frame 1 too.
  BagOptions o;
  o.pair_tolerance_s = 0.05;
  seq = SequenceReader::open(dir / "run.bag", "", o, &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(seq->size(), 3u);
}

TEST(RosBagSequence, TopicsMissingOrAmbiguousAreRefusedListingTheImageTopics) {
  SKIP_WITHOUT_BAGS();
  TempDir dir;
  writeBag(dir / "run.bag", BagSpec{});
  std::string why;
  BagOptions o;
  o.left_topic = "/nope/image_raw";
  o.right_topic = kRight;
  EXPECT_FALSE(SequenceReader::open(dir / "run.bag", "", o, &why));
  EXPECT_NE(why.find("left image topic '/nope/image_raw' is not an image topic"), std::string::npos)
      << why;
  EXPECT_NE(why.find("/cam0/image_raw (sensor_msgs/Image, 3 messages)"), std::string::npos) << why;
  // Topics by names the defaults do not know: refused, listing them; given, read.
  BagSpec s;
  s.left = "/front/image";
  s.right = "/rear/image";
  s.camera_info = false;
  writeBag(dir / "odd.bag", s);
  EXPECT_FALSE(SequenceReader::open(dir / "odd.bag", "", &why));
  EXPECT_NE(why.find("give the left and right image topics"), std::string::npos) << why;
  EXPECT_NE(why.find("/front/image (sensor_msgs/Image, 3 messages)"), std::string::npos) << why;
  o.left_topic = "/front/image";
  o.right_topic = "/rear/image";
  writeBag(dir / "odd.bag", s);
  const std::string rig = dir / "rig";
  test::write(rig + "/left.yaml", test::rosCameraInfo(0, test::eurocCv()));
  test::write(rig + "/right.yaml", test::rosCameraInfo(1, test::eurocCv()));
  auto seq = SequenceReader::open(dir / "odd.bag", rig, o, &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
}

TEST(RosBagSequence, WithoutCameraInfoTheRigMustBeGiven) {
  SKIP_WITHOUT_BAGS();
  TempDir dir;
  BagSpec s;
  s.camera_info = false;
  writeBag(dir / "run.bag", s);
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir / "run.bag", "", &why));
  EXPECT_NE(why.find("no rig: no sensor_msgs/CameraInfo on /cam0/camera_info"), std::string::npos)
      << why;
  EXPECT_NE(why.find("give a rig file"), std::string::npos) << why;
  test::write(dir / "camchain.yaml", test::kalibrCamchain());
  auto seq = SequenceReader::open(dir / "run.bag", dir / "camchain.yaml", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(seq->rigInfo().format, "Kalibr camchain");
}

TEST(RosBagSequence, TruncatedBagIsRefused) {
  SKIP_WITHOUT_BAGS();
  TempDir dir;
  writeBag(dir / "run.bag", BagSpec{});
  const auto size = std::filesystem::file_size(dir / "run.bag");
  for (const std::uintmax_t keep : {size / 2, std::uintmax_t{20}, std::uintmax_t{0}}) {
    std::filesystem::copy_file(dir / "run.bag", dir / "cut.bag",
                               std::filesystem::copy_options::overwrite_existing);
    test::truncateFile(dir / "cut.bag", keep);
    std::string why;
    auto seq = SequenceReader::open(dir / "cut.bag", "", &why);
    if (seq) {  // the index survived: every frame is then read or skipped, never garbage
      SequenceFrame f;
      while (seq->next(&f, &why) != ReadStatus::End) {
      }
      continue;
    }
    EXPECT_NE(why.find(dir / "cut.bag"), std::string::npos) << why;
    EXPECT_NE(why.find("not a readable ROS 1 bag"), std::string::npos) << keep << ": " << why;
  }
}

TEST(RosBagSequence, PosesFromPoseStampedOdometryAndTfAreInterpolatedAtEachFrame) {
  SKIP_WITHOUT_BAGS();
  TempDir dir;
  // The rig moves along x at 1 m/s and turns at 0.5 rad/s; poses at 40 ms, images at 50 ms.
  auto truth = [](std::int64_t t) {
    const double s = static_cast<double>(t - kT0) * 1e-9;
    return std::array<double, 3>{-1.5 + s, 0.2 - 0.5 * s,
                                 3.12 + 0.5 * s};  // crosses pi at 40 .. 80 ms
  };
  for (const BagPoseKind kind :
       {BagPoseKind::PoseStamped, BagPoseKind::Odometry, BagPoseKind::Tf}) {
    const std::string path = dir / ("poses" + std::to_string(static_cast<int>(kind)) + ".bag");
    {
      std::string why;
      auto w = BagWriter::create(path, &why);
      ASSERT_TRUE(w) << why;
      for (int cam = 0; cam < 2; ++cam)
        ASSERT_TRUE(w->writeCameraInfo("/cam" + std::to_string(cam) + "/camera_info", kT0, "cam",
                                       cameraInfo(cam), &why));
      for (int k = 0; k < 3; ++k)
        for (int eye = 0; eye < 2; ++eye)
          ASSERT_TRUE(w->writeImage(eye ? kRight : kLeft, kT0 + k * kPeriod, "cam", grey(eye, k),
                                    "mono8", &why));
      for (int j = 0; j <= 3; ++j) {  // 0, 40, 80, 120 ms: frame 2 (100 ms) is inside
        const std::int64_t t = kT0 + j * 40000000LL;
        const auto p = truth(t);
        if (kind == BagPoseKind::Tf) {  // another frame's transform on the same topic
          ASSERT_TRUE(w->writePose("/tf", kind, t, "world", "imu", 9.0, 9.0, 0.0, &why));
        }
        ASSERT_TRUE(w->writePose(kind == BagPoseKind::Tf ? "/tf" : "/rig/pose", kind, t, "world",
                                 "base_link", p[0], p[1], p[2], &why))
            << why;
      }
      ASSERT_TRUE(w->close(&why)) << why;
    }
    BagOptions o;
    o.poses_topic = kind == BagPoseKind::Tf ? "/tf" : "/rig/pose";
    o.poses_frame = kind == BagPoseKind::Tf ? "base_link" : "";
    std::string why;
    auto seq = SequenceReader::open(path, "", o, &why);
    ASSERT_TRUE(seq) << why;
    EXPECT_TRUE(seq->hasPoses());
    SequenceFrame f;
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
      ASSERT_TRUE(f.pose);
      const auto p = truth(kT0 + k * kPeriod);
      EXPECT_NEAR(f.pose->r.x(), p[0], 1e-9) << "frame " << k;
      EXPECT_NEAR(f.pose->r.y(), p[1], 1e-9) << "frame " << k;
      // The heading along the shorter arc (the truth crosses pi between 40 and 80 ms).
      EXPECT_NEAR(std::remainder(f.pose->theta - p[2], 2.0 * kPi), 0.0, 1e-9) << "frame " << k;
    }
    // A tf topic without the child frame is refused with the remedy.
    if (kind == BagPoseKind::Tf) {
      o.poses_frame.clear();
      EXPECT_FALSE(SequenceReader::open(path, "", o, &why));
      EXPECT_NE(why.find("give the child frame of the pose"), std::string::npos) << why;
    }
  }
  // A frame outside the poses' span is skipped, naming the span.
  std::string why;
  {
    auto w = BagWriter::create(dir / "short.bag", &why);
    ASSERT_TRUE(w) << why;
    for (int cam = 0; cam < 2; ++cam)
      ASSERT_TRUE(w->writeCameraInfo("/cam" + std::to_string(cam) + "/camera_info", kT0, "cam",
                                     cameraInfo(cam), &why));
    for (int k = 0; k < 3; ++k)
      for (int eye = 0; eye < 2; ++eye)
        ASSERT_TRUE(w->writeImage(eye ? kRight : kLeft, kT0 + k * kPeriod, "cam", grey(eye, k),
                                  "mono8", &why));
    for (const std::int64_t t : {kT0, kT0 + std::int64_t{60000000}})
      ASSERT_TRUE(
          w->writePose("/odom", BagPoseKind::Odometry, t, "odom", "base_link", 1, 2, 0, &why));
    ASSERT_TRUE(w->close(&why)) << why;
  }
  BagOptions o;
  o.poses_topic = "/odom";
  auto seq = SequenceReader::open(dir / "short.bag", "", o, &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_NE(why.find("no pose at its stamp"), std::string::npos) << why;
  // A poses topic not in the bag is named, with the pose topics there are.
  o.poses_topic = "/rig/pose";
  EXPECT_FALSE(SequenceReader::open(dir / "short.bag", "", o, &why));
  EXPECT_NE(why.find("poses topic '/rig/pose' is not in the bag (pose topics: /odom "
                     "(nav_msgs/Odometry))"),
            std::string::npos)
      << why;
}

// A record whose length runs past the file (a header or data length of gigabytes, as a corrupt
// or hostile bag has) is refused from its offset before the bag library allocates for it.
TEST(RosBagSequence, ALengthPastTheFileIsRefusedBeforeTheLibraryReadsIt) {
  TempDir dir;
  std::string bag = "#ROSBAG V2.0\n";
  bag += std::string("\xf0\xff\xff\x7f", 4);  // header_len 2 GiB
  bag += std::string(64, 'x');
  test::write(dir / "huge.bag", bag);
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir / "huge.bag", "", &why));
  EXPECT_NE(why.find("huge.bag"), std::string::npos) << why;
  if (rosbagSupported()) {  // without bag support every bag is refused naming the packages
    EXPECT_NE(why.find("byte 13 runs past its end"), std::string::npos) << why;
  }
}

// A file that is no whole bag is refused naming it, in either build: without bag support the
// message names the Debian packages to install, with it the reader's own reason.
TEST(RosBagSequence, ABagIsRefusedNamingTheFileAndWithoutBagSupportThePackages) {
  TempDir dir;
  test::write(dir / "run.bag", "#ROSBAG V2.0\n");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir / "run.bag", "", &why));
  EXPECT_NE(why.find("run.bag"), std::string::npos) << why;
  if (rosbagSupported())
    EXPECT_EQ(why.find("librosbag-storage-dev"), std::string::npos) << why;
  else
    EXPECT_NE(why.find("librosbag-storage-dev"), std::string::npos) << why;
}

}  // namespace
}  // namespace nbv
