// Sequences and other tools' rigs: an ASL sequence finds EuRoC's sensor.yaml pair, a rig without
// an image size takes the first image's, frames carry the recorded clock (ASL data.csv, times.csv).
#include <gtest/gtest.h>

#include <filesystem>

#include "io/io_test_util.hpp"
#include "io/rig_fixtures.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv_test/asl_copy.hpp"

namespace nbv {
namespace {

namespace fs = std::filesystem;
using test::TempDir;

// A nbv-layout sequence of n EuRoC-sized (752x480) gray frames with a placeholder rig.
void writeEurocSizedSequence(const std::string& dir, int n) {
  RigFile rf;
  rf.rig.image_width = test::kEurocWidth;
  rf.rig.image_height = test::kEurocHeight;
  rf.rig.focal_px = 400.0;
  rf.rig.cx = 376.0;
  rf.rig.cy = 240.0;
  rf.rig.baseline_m = 0.1;
  std::string why;
  auto w = SequenceWriter::create(dir, rf, nullptr, &why);
  ASSERT_TRUE(w) << why;
  for (int k = 0; k < n; ++k) {
    cv::Mat img(test::kEurocHeight, test::kEurocWidth, CV_8UC1, cv::Scalar(40 * k));
    ASSERT_TRUE(w->write(k, img, img, Pose2{}, &why)) << why;
  }
}

TEST(SequenceRig, AslSequenceWithoutRigFileUsesItsSensorYamlPair) {
  TempDir dir;
  writeEurocSizedSequence(dir / "seq", 3);
  std::string why;
  test::AslCopyOptions times;
  ASSERT_TRUE(test::writeAslCopy(dir / "seq", dir / "asl", &why, times)) << why;
  fs::remove(dir / "asl/rig.yaml");
  // Without sensor.yaml: the missing rig is named.
  EXPECT_FALSE(SequenceReader::open(dir / "asl", "", &why));
  EXPECT_NE(why.find("rig.yaml: cannot open rig file"), std::string::npos) << why;
  EXPECT_NE(why.find("mav0/cam0/sensor.yaml"), std::string::npos) << why;
  test::writeEurocSensors(dir / "asl");
  auto seq = SequenceReader::open(dir / "asl", "", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_NEAR(seq->rig().rig.baseline_m, test::eurocBaseline(), 1e-6);
  EXPECT_EQ(seq->rig().rig.image_width, 752);
  ASSERT_TRUE(seq->rig().model);
  SequenceFrame f;
  for (int k = 0; k < 3; ++k) {
    ASSERT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
    ASSERT_TRUE(f.timestamp_ns);
    EXPECT_EQ(*f.timestamp_ns, times.start_ns + k * times.period_ns);
    EXPECT_NE(f.name.find(std::to_string(*f.timestamp_ns)), std::string::npos) << f.name;
  }
  // A rig.yaml beside it wins over the sensor.yaml pair; --rig wins over both.
  RigFile own = seq->rig();
  own.rig.baseline_m = 0.2;
  ASSERT_TRUE(saveRigFile(dir / "asl/rig.yaml", own, &why)) << why;
  seq = SequenceReader::open(dir / "asl", "", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_DOUBLE_EQ(seq->rig().rig.baseline_m, 0.2);
  seq = SequenceReader::open(
      dir / "asl", dir / "asl/mav0/cam0/sensor.yaml" + "," + dir / "asl/mav0/cam1/sensor.yaml",
      &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_NEAR(seq->rig().rig.baseline_m, test::eurocBaseline(), 1e-6);
}

TEST(SequenceRig, StereoCalibRigTakesTheFirstImageSize) {
  TempDir dir;
  writeEurocSizedSequence(dir / "seq", 2);
  test::writeStereoCalib(dir / "calib", test::eurocCv(), 0.11);  // a 0.11 m square: b = 1.0 squares
  std::string why;
  // T in squares of 11 cm: b = 1.0007 "m" passes the range check; the size is the images'.
  auto seq = SequenceReader::open(dir / "seq", dir / "calib", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(seq->rig().rig.image_width, 752);
  EXPECT_EQ(seq->rig().rig.image_height, 480);
  // An empty sequence is refused as such (its listing comes before the rig).
  std::filesystem::create_directories(dir / "empty/left");
  std::filesystem::create_directories(dir / "empty/right");
  EXPECT_FALSE(SequenceReader::open(dir / "empty", dir / "calib", &why));
  EXPECT_NE(why.find("empty sequence"), std::string::npos) << why;
}

TEST(SequenceRig, TimesCsvGivesTheDesignLayoutAClock) {
  TempDir dir;
  writeEurocSizedSequence(dir / "seq", 3);
  std::string why;
  auto seq = SequenceReader::open(dir / "seq", "", &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  ASSERT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
  EXPECT_FALSE(f.timestamp_ns);  // no times.csv: no clock
  test::write(dir / "seq/times.csv", "frame,timestamp_ns\n0,1000\n2,3000000000123\n");
  seq = SequenceReader::open(dir / "seq", "", &why);
  ASSERT_TRUE(seq) << why;
  std::vector<std::optional<std::int64_t>> got;
  while (seq->next(&f, &why) == ReadStatus::Ok) got.push_back(f.timestamp_ns);
  ASSERT_EQ(got.size(), 3u);
  EXPECT_EQ(got[0], std::optional<std::int64_t>(1000));
  EXPECT_FALSE(got[1]);  // frame 1 has no row
  EXPECT_EQ(got[2], std::optional<std::int64_t>(3000000000123));
  // Bad rows are named by file and line.
  test::write(dir / "seq/times.csv", "frame,timestamp_ns\n0,1000\n0,2000\n");
  EXPECT_FALSE(SequenceReader::open(dir / "seq", "", &why));
  EXPECT_NE(why.find("times.csv:3: frame 0 appears twice"), std::string::npos) << why;
  test::write(dir / "seq/times.csv", "frame,timestamp_ns\n0,12.5\n");
  EXPECT_FALSE(SequenceReader::open(dir / "seq", "", &why));
  EXPECT_NE(why.find("times.csv:2"), std::string::npos) << why;
  test::write(dir / "seq/times.csv", "frame,time\n0,1\n");
  EXPECT_FALSE(SequenceReader::open(dir / "seq", "", &why));
  EXPECT_NE(why.find("expected the header 'frame,timestamp_ns'"), std::string::npos) << why;
}

}  // namespace
}  // namespace nbv
