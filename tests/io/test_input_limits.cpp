// The input limits of issue 21 at the library level: PNG headers read before decoding, whole-file
// outputs that never replace a special file, poses and truths within their physical range, the
// rig plausibility check shared by nbv's own rig files and other tools'.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "io_test_util.hpp"
#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv_test/png_header.hpp"

namespace nbv {
namespace {
namespace fs = std::filesystem;
using test::readText;
using test::TempDir;
using test::writeText;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string pngHead(std::uint32_t w, std::uint32_t h, int depth, int colour) {
  return test::pngHeaderBytes(w, h, depth, colour);
}

std::optional<PngHeader> parse(const std::string& bytes, std::string* why) {
  return parsePngHeader(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), why);
}

TEST(PngHeader, GivesSizeDepthAndDecodedBytesOfEveryColourType) {
  struct Case {
    int depth, colour, channels;
  } cases[] = {{8, 0, 1}, {16, 0, 1}, {1, 0, 1}, {8, 2, 3}, {16, 2, 3},
               {8, 3, 3}, {4, 3, 3},  {8, 4, 2}, {8, 6, 4}, {16, 6, 4}};
  for (const Case& c : cases) {
    std::string why;
    const auto h = parse(pngHead(640, 480, c.depth, c.colour), &why);
    ASSERT_TRUE(h) << c.depth << "/" << c.colour << ": " << why;
    EXPECT_EQ(h->width, 640);
    EXPECT_EQ(h->height, 480);
    EXPECT_EQ(h->bit_depth, c.depth);
    EXPECT_EQ(h->channels(), c.channels);
    EXPECT_EQ(h->decodedBytes(), 640LL * 480 * c.channels * (c.depth == 16 ? 2 : 1));
  }
}

TEST(PngHeader, MatchesWhatOpenCvEncodes) {
  TempDir dir;
  std::vector<uchar> png;
  cv::imencode(".png", cv::Mat(12, 16, CV_16UC3, cv::Scalar(1, 2, 3)), png);
  writeText(dir / "a.png", std::string(png.begin(), png.end()));
  std::string why;
  const auto h = readPngHeader(dir / "a.png", &why);
  ASSERT_TRUE(h) << why;
  EXPECT_EQ(h->width, 16);
  EXPECT_EQ(h->height, 12);
  EXPECT_EQ(h->bit_depth, 16);
  EXPECT_EQ(h->colour_type, 2);
}

TEST(PngHeader, RefusesFormatsPngDoesNotDefine) {
  std::string why;
  for (auto [depth, colour] : {std::pair{16, 3}, {3, 0}, {4, 2}, {8, 5}, {8, 7}, {0, 0}}) {
    EXPECT_FALSE(parse(pngHead(8, 8, depth, colour), &why)) << depth << "/" << colour;
    EXPECT_TRUE(contains(why, "is not a PNG format")) << why;
  }
  EXPECT_FALSE(parse(pngHead(8, 8, 8, 0).substr(0, 20), &why));
  EXPECT_EQ(why, "corrupt PNG image (no IHDR header chunk)");
  EXPECT_FALSE(parse("GIF89a", &why));
  EXPECT_EQ(why, "not a PNG image (bad signature)");
  EXPECT_FALSE(parse(pngHead(0, 8, 8, 0), &why));
  EXPECT_TRUE(contains(why, "PNG image of 0x8 px")) << why;
}

TEST(PngHeader, AnImageAboveTheFrameLimitIsRefusedFromItsFirst33Bytes) {
  TempDir dir;
  // 16384 x 16384 16-bit RGBA (2 GiB decoded), but within kMaxImageSide per side; the rest of
  // the file is missing: only the header may be read.
  writeText(dir / "bomb.png", pngHead(16384, 16384, 16, 6));
  std::string why;
  EXPECT_FALSE(readPngHeader(dir / "bomb.png", &why));
  EXPECT_TRUE(contains(why, "PNG image of 16384x16384 px")) << why;
  EXPECT_FALSE(readPng(dir / "bomb.png", &why));
  EXPECT_TRUE(contains(why, "at most 16777216 px")) << why;
  EXPECT_TRUE(parse(pngHead(4096, 4096, 16, 6), &why)) << why;
  EXPECT_FALSE(parse(pngHead(4097, 4096, 8, 0), &why));
}

TEST(SequenceReader, UnequalEyesAreSkippedFromTheHeadersWithoutDecoding) {
  TempDir dir;
  RigFile rf;
  rf.rig.image_width = 24;
  rf.rig.image_height = 16;
  rf.rig.focal_px = 30;
  rf.rig.cx = 12;
  rf.rig.cy = 8;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", rf, &why)) << why;
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  // Headers only (no image data, no IEND): decoding either would fail as "truncated".
  writeText(dir / "left/000000.png", pngHead(24, 16, 8, 0));
  writeText(dir / "right/000000.png", pngHead(28, 16, 8, 0));
  writeText(dir / "left/000001.png", pngHead(48, 32, 8, 0));
  writeText(dir / "right/000001.png", pngHead(48, 32, 8, 0));
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  ASSERT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_EQ(why,
            dir / "left/000000.png" + " is 24x16 but " + (dir / "right/000000.png") + " is 28x16");
  ASSERT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_EQ(why, dir / "left/000001.png" + " is 48x32 but the rig says 24x16");
}

TEST(AtomicFile, RefusesToReplaceASymlinkAFifoOrAFolder) {
  TempDir dir;
  writeText(dir / "target", "keep");
  fs::create_symlink(dir / "target", dir / "link");
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0600), 0);
  fs::create_directories(dir / "folder");
  for (const char* name : {"link", "fifo", "folder"}) {
    std::string why;
    EXPECT_FALSE(writeFileAtomic(dir / name, "new", &why)) << name;
    EXPECT_TRUE(contains(why, "nbv replaces only regular files")) << why;
    EXPECT_FALSE(csv::Writer::createAtomic(dir / name, &why)) << name;
    EXPECT_FALSE(csv::Writer::create(dir / name, false, &why)) << name;
  }
  EXPECT_TRUE(fs::is_symlink(dir / "link"));
  EXPECT_TRUE(fs::is_fifo(dir / "fifo"));
  EXPECT_EQ(readText(dir / "target"), "keep");
  std::string why;
  EXPECT_TRUE(contains((checkReplaceable(dir / "link", &why), why), "a symbolic link")) << why;
  EXPECT_TRUE(contains((checkReplaceable(dir / "fifo", &why), why), "a FIFO")) << why;
  EXPECT_TRUE(contains((checkReplaceable("/dev/null", &why), why), "a device node")) << why;
  EXPECT_FALSE(checkReplaceable("", &why));
  EXPECT_FALSE(checkReplaceable("", nullptr));
  // A regular file and a new name are fine.
  EXPECT_TRUE(writeFileAtomic(dir / "target", "new", &why)) << why;
  EXPECT_EQ(readText(dir / "target"), "new");
  EXPECT_TRUE(checkReplaceable(dir / "new-name", nullptr));
}

TEST(GroundTruthCsv, PosesAndTruthsOutsideTheirPhysicalRangeNameFileLineAndColumn) {
  TempDir dir;
  std::string why;
  writeText(dir / "poses.csv", "frame,x,y,theta\n0,0,0,0\n1,1e200,0,0\n");
  EXPECT_FALSE(readPosesCsv(dir / "poses.csv", &why));
  EXPECT_TRUE(contains(why, dir / "poses.csv" + ":3: column 2 ('x'): 1e200 m is outside the range"))
      << why;
  writeText(dir / "poses.csv", "frame,x,y,theta\n0,0,0,1e30\n");
  EXPECT_FALSE(readPosesCsv(dir / "poses.csv", &why));
  EXPECT_TRUE(contains(why, "('theta'): 1e30 rad is outside the range")) << why;
  writeText(dir / "targets.csv", "id,x,y\n0,0,1e308\n");
  EXPECT_FALSE(readTargetsCsv(dir / "targets.csv", &why));
  EXPECT_TRUE(contains(why, dir / "targets.csv" + ":2: column 3 ('y'): 1e308 m is outside")) << why;
  // The limits themselves are in range.
  writeText(dir / "targets.csv", "id,x,y\n0,10000,-10000\n");
  EXPECT_TRUE(readTargetsCsv(dir / "targets.csv", &why)) << why;
}

TEST(RigPlausibility, NbvsOwnRigFileIsCheckedLikeOtherToolsFiles) {
  TempDir dir;
  struct Case {
    double baseline, focal, cx;
    int width;
    const char* says;
  } cases[] = {
      {1e300, 228.5, 160, 320, "baseline_m 1e+300 m is outside 0.001 .. 2 m"},
      {1e-4, 228.5, 160, 320, "baseline_m 0.0001 m is outside"},
      {0.05, 1e-300, 160, 320, "focal_px 1e-300 px gives a horizontal field of view of"},
      {0.05, 1e9, 160, 320, "focal_px 1e+09 px gives"},
      {0.05, 228.5, -1, 320, "principal point (cx, cy) = (-1, 120) px is outside the 320x240"},
      {0.05, 10, 4, 8, "image size 8x240 px is below the minimum of 16 px per side"},
  };
  for (const Case& c : cases) {
    RigFile rf;
    rf.rig.image_width = c.width;
    rf.rig.image_height = 240;
    rf.rig.focal_px = c.focal;
    rf.rig.cx = c.cx;
    rf.rig.cy = 120;
    rf.rig.baseline_m = c.baseline;
    std::string why;
    ASSERT_TRUE(saveRigFile(dir / "rig.yaml", rf, &why)) << why;
    EXPECT_FALSE(loadRigFile(dir / "rig.yaml", &why)) << c.says;
    EXPECT_TRUE(contains(why, c.says)) << why;
    EXPECT_FALSE(checkPlausibleRig(rf.rig, nullptr));
  }
  EXPECT_TRUE(checkPlausibleRig(StereoRig{}, nullptr));
}

}  // namespace
}  // namespace nbv
