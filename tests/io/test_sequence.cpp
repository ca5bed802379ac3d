#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "io_test_util.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv_test/asl_copy.hpp"
#include "nbv_test/rectify_support.hpp"

using namespace nbv;
using nbv::test::readText;
using nbv::test::TempDir;
using nbv::test::writeText;
namespace fs = std::filesystem;

namespace {

RigFile smallRigFile() {
  RigFile rf;
  rf.rig.image_width = 64;
  rf.rig.image_height = 48;
  rf.rig.focal_px = 40.0;
  rf.rig.cx = 32.0;
  rf.rig.cy = 24.0;
  rf.rig.baseline_m = 0.05;
  return rf;
}

cv::Mat noiseImage(int seed, int type = CV_8UC1, cv::Size size = {64, 48}) {
  cv::Mat img(size, type);
  cv::RNG rng(static_cast<std::uint64_t>(seed) + 1);
  rng.fill(img, cv::RNG::UNIFORM, 0, type == CV_16UC1 ? 65535 : 255);
  return img;
}

Pose2 poseOfFrame(int k) {
  Pose2 p;
  p.r = Vec2(0.1 * k + 1.0 / 3.0, -0.2 * k);
  p.theta = wrapAngle(0.37 * k - 1.0);
  return p;
}

const std::vector<std::pair<int, Vec2>> kTargets{{0, Vec2(1.5, 0.25)}, {7, Vec2(-0.1, 1.0 / 7)}};

// Writes frames 0..n-1 through SequenceWriter.
void writeSequence(const std::string& dir, int n, bool with_targets = true) {
  std::string why;
  auto w = SequenceWriter::create(dir, smallRigFile(), with_targets ? &kTargets : nullptr, &why);
  ASSERT_TRUE(w) << why;
  for (int k = 0; k < n; ++k)
    ASSERT_TRUE(w->write(k, noiseImage(2 * k), noiseImage(2 * k + 1), poseOfFrame(k), &why)) << why;
}

bool sameImage(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

struct ReadAll {
  std::vector<SequenceFrame> ok;
  std::vector<std::string> skipped;
};

ReadAll readAll(SequenceReader& seq) {
  ReadAll out;
  SequenceFrame f;
  std::string why;
  for (ReadStatus s; (s = seq.next(&f, &why)) != ReadStatus::End;) {
    if (s == ReadStatus::Ok)
      out.ok.push_back(f);
    else
      out.skipped.push_back(why);
  }
  return out;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace

// --- writing and reading ---------------------------------------------------------------------

TEST(Sequence, WriterOutputReadsBackExactly) {
  TempDir dir;
  writeSequence(dir.str(), 5);
  EXPECT_TRUE(fs::exists(dir / "left/000004.png"));
  EXPECT_TRUE(fs::exists(dir / "right/000000.png"));
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(seq->layout(), SequenceLayout::Design);
  EXPECT_EQ(seq->size(), 5u);
  EXPECT_TRUE(seq->hasPoses());
  EXPECT_EQ(seq->rig().rig.focal_px, 40.0);
  ASSERT_TRUE(seq->targets());
  ASSERT_EQ(seq->targets()->size(), 2u);
  for (std::size_t i = 0; i < kTargets.size(); ++i) {
    EXPECT_EQ((*seq->targets())[i].first, kTargets[i].first);
    EXPECT_EQ((*seq->targets())[i].second, kTargets[i].second);  // bit-exact round trip
  }
  const ReadAll all = readAll(*seq);
  ASSERT_TRUE(all.skipped.empty()) << all.skipped.front();
  ASSERT_EQ(all.ok.size(), 5u);
  for (int k = 0; k < 5; ++k) {
    const SequenceFrame& f = all.ok[k];
    EXPECT_EQ(f.index, k);
    EXPECT_EQ(f.name, "left/" + frameFileName(k));
    EXPECT_TRUE(sameImage(f.left, noiseImage(2 * k))) << "PNG must be lossless";
    EXPECT_TRUE(sameImage(f.right, noiseImage(2 * k + 1)));
    ASSERT_TRUE(f.pose);
    EXPECT_EQ(f.pose->r, poseOfFrame(k).r);
    EXPECT_EQ(f.pose->theta, poseOfFrame(k).theta);
  }
  SequenceFrame f;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::End);
}

TEST(Sequence, ColourAndSixteenBitImagesAreConvertedToEightBitGreyWithANote) {
  TempDir dir;
  std::string why;
  auto w = SequenceWriter::create(dir.str(), smallRigFile(), nullptr, &why);
  ASSERT_TRUE(w) << why;
  ASSERT_TRUE(w->write(0, noiseImage(1, CV_8UC3), noiseImage(2, CV_8UC3), Pose2{}, &why)) << why;
  ASSERT_TRUE(w->write(1, noiseImage(3, CV_16UC1), noiseImage(4, CV_16UC1), Pose2{}, &why)) << why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  ASSERT_EQ(all.ok.size(), 2u);
  cv::Mat grey, grey16;
  cv::cvtColor(noiseImage(1, CV_8UC3), grey, cv::COLOR_BGR2GRAY);
  noiseImage(4, CV_16UC1).convertTo(grey16, CV_8U, 255.0 / 65535.0);
  EXPECT_TRUE(sameImage(all.ok[0].left, grey));
  EXPECT_TRUE(sameImage(all.ok[1].right, grey16));
  EXPECT_EQ(all.ok[0].conversion, "8-bit colour converted to 8-bit grey");
  EXPECT_EQ(all.ok[1].conversion, "16-bit grey converted to 8-bit grey");
  EXPECT_FALSE(seq->targets());
}

TEST(Sequence, WithoutPosesTheRigIsAtTheOrigin) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  fs::remove(dir / "poses.csv");
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_FALSE(seq->hasPoses());
  const ReadAll all = readAll(*seq);
  ASSERT_EQ(all.ok.size(), 3u);
  for (const auto& f : all.ok) {
    ASSERT_TRUE(f.pose);
    EXPECT_EQ(f.pose->r, Vec2::Zero());
    EXPECT_EQ(f.pose->theta, 0.0);
  }
}

TEST(Sequence, PosesFileIsFlushedPerFrameWhileTheWriterRuns) {
  // A run killed after frame 2 leaves frames 0..2 complete: read while the writer is still open.
  TempDir dir;
  std::string why;
  auto w = SequenceWriter::create(dir.str(), smallRigFile(), nullptr, &why);
  ASSERT_TRUE(w) << why;
  for (int k = 0; k < 3; ++k)
    ASSERT_TRUE(w->write(k, noiseImage(k), noiseImage(k), poseOfFrame(k), &why)) << why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  EXPECT_EQ(all.ok.size(), 3u);
  EXPECT_TRUE(all.skipped.empty());
  EXPECT_EQ(w->framesWritten(), 3);
  // No temporary files are left behind.
  for (const auto& e : fs::directory_iterator(dir / "left"))
    EXPECT_EQ(e.path().extension(), ".png") << e.path();
}

TEST(Sequence, WriterRejectsBadFramesWithAReason) {
  TempDir dir;
  std::string why;
  auto w = SequenceWriter::create(dir.str(), smallRigFile(), nullptr, &why);
  ASSERT_TRUE(w) << why;
  ASSERT_TRUE(w->write(3, noiseImage(0), noiseImage(1), Pose2{}, &why)) << why;
  EXPECT_FALSE(w->write(3, noiseImage(0), noiseImage(1), Pose2{}, &why));
  EXPECT_TRUE(contains(why, "strictly increasing")) << why;
  EXPECT_FALSE(w->write(4, noiseImage(0, CV_8UC1, {32, 48}), noiseImage(1), Pose2{}, &why));
  EXPECT_TRUE(contains(why, "images are 32x48 and 64x48, the rig is 64x48")) << why;
  Pose2 nan_pose;
  nan_pose.theta = std::nan("");
  EXPECT_FALSE(w->write(5, noiseImage(0), noiseImage(1), nan_pose, &why));
  EXPECT_TRUE(contains(why, "not finite")) << why;
  EXPECT_FALSE(w->write(1000000, noiseImage(0), noiseImage(1), Pose2{}, &why));
  EXPECT_TRUE(contains(why, "0..999999")) << why;
  // A folder that already holds a sequence is not overwritten.
  EXPECT_FALSE(SequenceWriter::create(dir.str(), smallRigFile(), nullptr, &why));
  EXPECT_TRUE(contains(why, "already holds frames")) << why;
}

// --- ASL / EuRoC layout ----------------------------------------------------------------------

TEST(SequenceAsl, CopyReadsAsTheSameFrames) {
  TempDir dir;
  const std::string seq_dir = dir / "seq", asl_dir = dir / "asl";
  writeSequence(seq_dir, 4);
  std::string why;
  ASSERT_TRUE(test::writeAslCopy(seq_dir, asl_dir, &why)) << why;
  EXPECT_TRUE(fs::exists(asl_dir + "/mav0/cam0/data/1403636579763555584.png"));
  EXPECT_EQ(readText(asl_dir + "/mav0/cam1/data.csv").substr(0, 26), "#timestamp [ns],filename\n1");
  auto a = SequenceReader::open(seq_dir, "", &why);
  auto b = SequenceReader::open(asl_dir, "", &why);
  ASSERT_TRUE(a && b) << why;
  EXPECT_EQ(b->layout(), SequenceLayout::Asl);
  EXPECT_EQ(b->size(), a->size());
  ASSERT_TRUE(b->targets());
  EXPECT_EQ(b->targets()->size(), kTargets.size());
  EXPECT_EQ(b->rig().rig.focal_px, a->rig().rig.focal_px);
  const ReadAll ra = readAll(*a), rb = readAll(*b);
  ASSERT_EQ(rb.ok.size(), ra.ok.size());
  for (std::size_t i = 0; i < ra.ok.size(); ++i) {
    EXPECT_EQ(rb.ok[i].index, ra.ok[i].index);
    EXPECT_TRUE(sameImage(rb.ok[i].left, ra.ok[i].left));
    EXPECT_TRUE(sameImage(rb.ok[i].right, ra.ok[i].right));
    EXPECT_EQ(rb.ok[i].pose->r, ra.ok[i].pose->r);
    EXPECT_EQ(rb.ok[i].pose->theta, ra.ok[i].pose->theta);
    EXPECT_NEAR(rb.ok[i].timestamp_s, 1403636579.763555584 + 0.05 * static_cast<double>(i), 1e-6);
    EXPECT_TRUE(contains(rb.ok[i].name, "mav0/cam0/data/")) << rb.ok[i].name;
  }
}

TEST(SequenceAsl, RigComesFromTheGivenPath) {
  TempDir dir;
  writeSequence(dir / "seq", 2);
  std::string why;
  ASSERT_TRUE(test::writeAslCopy(dir / "seq", dir / "asl", &why)) << why;
  fs::rename(dir / "asl/rig.yaml", dir / "elsewhere.yaml");
  EXPECT_FALSE(SequenceReader::open(dir / "asl", "", &why));
  EXPECT_TRUE(contains(why, dir / "asl/rig.yaml")) << why;
  auto seq = SequenceReader::open(dir / "asl", dir / "elsewhere.yaml", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(readAll(*seq).ok.size(), 2u);
}

TEST(SequenceAsl, UnmatchedTimestampsAreSkippedAndReported) {
  TempDir dir;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", smallRigFile(), &why)) << why;
  for (const char* cam : {"cam0", "cam1"})
    fs::create_directories(dir / ("mav0/" + std::string(cam) + "/data"));
  for (const std::string t : {"100", "200", "300"})
    cv::imwrite(dir / ("mav0/cam0/data/" + t + ".png"), noiseImage(1));
  for (const std::string t : {"100", "300", "400"})
    cv::imwrite(dir / ("mav0/cam1/data/" + t + ".png"), noiseImage(2));
  writeText(dir / "mav0/cam0/data.csv",
            "#timestamp [ns],filename\n100,100.png\n200,200.png\n300,300.png\n");
  writeText(dir / "mav0/cam1/data.csv",
            "#timestamp [ns],filename\r\n100,100.png\r\n300,300.png\r\n400,400.png\r\n");
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(seq->size(), 4u);
  const ReadAll all = readAll(*seq);
  ASSERT_EQ(all.ok.size(), 2u);
  EXPECT_EQ(all.ok[0].index, 0);
  EXPECT_EQ(all.ok[1].index, 2);
  EXPECT_DOUBLE_EQ(all.ok[1].timestamp_s, 300e-9);
  ASSERT_EQ(all.skipped.size(), 2u);
  EXPECT_EQ(all.skipped[0], dir / "mav0/cam0/data/200.png" +
                                ": left frame without a right frame of the same timestamp in " +
                                dir / "mav0/cam1/data.csv");
  EXPECT_EQ(all.skipped[1], dir / "mav0/cam1/data/400.png" +
                                ": right frame without a left frame of the same timestamp in " +
                                dir / "mav0/cam0/data.csv");
}

TEST(SequenceAsl, MalformedDataCsvNamesFileAndLine) {
  TempDir dir;
  std::string why;
  writeSequence(dir / "seq", 2);
  ASSERT_TRUE(test::writeAslCopy(dir / "seq", dir / "asl", &why)) << why;
  writeText(dir / "asl/mav0/cam1/data.csv", "#timestamp [ns],filename\n12x,a.png\n");
  EXPECT_FALSE(SequenceReader::open(dir / "asl", "", &why));
  EXPECT_EQ(why, dir / "asl/mav0/cam1/data.csv" + ":2: column 1: '12x' is not an integer");
  fs::remove(dir / "asl/mav0/cam1/data.csv");
  EXPECT_FALSE(SequenceReader::open(dir / "asl", "", &why));
  EXPECT_EQ(why, dir / "asl/mav0/cam1/data.csv" + ": cannot open");
}

// --- bad input: the whole sequence is unusable --------------------------------------------------

TEST(SequenceBadInput, MissingRigFile) {
  TempDir dir;
  writeSequence(dir.str(), 2);
  fs::remove(dir / "rig.yaml");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "rig.yaml" + ": cannot open rig file");
}

TEST(SequenceBadInput, NoSuchFolder) {
  TempDir dir;
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir / "nope", "", &why));
  EXPECT_EQ(why, dir / "nope" + ": no such sequence folder");
}

TEST(SequenceBadInput, EmptyFolder) {
  TempDir dir;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir / "rig.yaml", smallRigFile(), &why)) << why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_TRUE(contains(why, dir.str() + ": empty or unknown sequence folder")) << why;
  fs::create_directories(dir / "left");
  fs::create_directories(dir / "right");
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_TRUE(contains(why, dir.str() + ": empty sequence")) << why;
}

TEST(SequenceBadInput, MissingRightFolder) {
  TempDir dir;
  writeSequence(dir.str(), 2);
  fs::remove_all(dir / "right");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_TRUE(contains(why, dir / "right" + ": missing folder")) << why;
}

TEST(SequenceBadInput, StrayFileInLeftIsSkippedWithAWarning) {
  TempDir dir;
  writeSequence(dir.str(), 2);
  fs::copy_file(dir / "left/000000.png", dir / "left/abc.png");
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  EXPECT_EQ(seq->size(), 2u);
  ASSERT_EQ(seq->warnings().size(), 1u);
  EXPECT_TRUE(
      contains(seq->warnings()[0], dir / "left/abc.png" + ": file name is not a frame number"))
      << seq->warnings()[0];
  EXPECT_EQ(readAll(*seq).ok.size(), 2u);
}

TEST(SequenceBadInput, PosesMalformedRow) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  writeText(dir / "poses.csv", "frame,x,y,theta\n0,0,0,0\n1,0.5,0\n2,0,0,0\n");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "poses.csv" + ":3: expected 4 fields (frame,x,y,theta), got 3");
}

TEST(SequenceBadInput, PosesNaN) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  writeText(dir / "poses.csv", "frame,x,y,theta\n0,0,0,0\n\n1,nan,0,0\n");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "poses.csv" + ":4: column 2 ('x'): 'nan' is not a finite number");
}

TEST(SequenceBadInput, PosesNonNumericFrameAndBadHeader) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  writeText(dir / "poses.csv", "frame,x,y,theta\nfirst,0,0,0\n");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "poses.csv" + ":2: column 1 ('frame'): 'first' is not an integer");
  writeText(dir / "poses.csv", "frame,x,y,heading\n0,0,0,0\n");
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "poses.csv" + ":1: expected the header 'frame,x,y,theta' or a data row");
}

TEST(SequenceBadInput, PosesDuplicateFrame) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  writeText(dir / "poses.csv", "0,0,0,0\n1,0,0,0\n0,1,1,1\n");  // header is optional
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "poses.csv" + ":3: frame 0 appears twice (first on line 1)");
}

TEST(SequenceBadInput, TargetsMalformed) {
  TempDir dir;
  writeSequence(dir.str(), 2);
  writeText(dir / "targets.csv", "id,x,y\n3,1.0,inf\n");
  std::string why;
  EXPECT_FALSE(SequenceReader::open(dir.str(), "", &why));
  EXPECT_EQ(why, dir / "targets.csv" + ":2: column 3 ('y'): 'inf' is not a finite number");
}

// --- bad input: one frame is skipped, the others are kept ---------------------------------------

TEST(SequenceBadFrame, LeftWithoutRight) {
  TempDir dir;
  writeSequence(dir.str(), 4);
  fs::remove(dir / "right/000002.png");
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  EXPECT_EQ(all.ok.size(), 3u);
  ASSERT_EQ(all.skipped.size(), 1u);
  EXPECT_EQ(all.skipped[0], dir / "left/000002.png" + ": left frame without its right frame " +
                                dir / "right/000002.png");
}

TEST(SequenceBadFrame, RightWithoutLeft) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  fs::remove(dir / "left/000000.png");
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  ASSERT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_EQ(f.index, 0);
  EXPECT_EQ(why, dir / "right/000000.png" + ": right frame without its left frame " +
                     dir / "left/000000.png");
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Ok);
  EXPECT_EQ(f.index, 1);
}

TEST(SequenceBadFrame, LeftAndRightSizesDiffer) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  cv::imwrite(dir / "right/000001.png", noiseImage(9, CV_8UC1, {32, 24}));
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  EXPECT_EQ(all.ok.size(), 2u);
  ASSERT_EQ(all.skipped.size(), 1u);
  EXPECT_EQ(all.skipped[0],
            dir / "left/000001.png" + " is 64x48 but " + dir / "right/000001.png" + " is 32x24");
}

TEST(SequenceBadFrame, SizeDiffersFromTheRig) {
  TempDir dir;
  writeSequence(dir.str(), 2);
  cv::imwrite(dir / "left/000001.png", noiseImage(9, CV_8UC1, {80, 60}));
  cv::imwrite(dir / "right/000001.png", noiseImage(8, CV_8UC1, {80, 60}));
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  EXPECT_EQ(all.ok.size(), 1u);
  ASSERT_EQ(all.skipped.size(), 1u);
  EXPECT_EQ(all.skipped[0], dir / "left/000001.png" + " is 80x60 but the rig says 64x48");
}

TEST(SequenceBadFrame, TruncatedPng) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  const std::string victim = dir / "right/000001.png";
  nbv::test::truncateFile(victim, fs::file_size(victim) / 2);
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  EXPECT_EQ(all.ok.size(), 2u);
  ASSERT_EQ(all.skipped.size(), 1u);
  EXPECT_TRUE(contains(all.skipped[0], victim + ": truncated PNG image")) << all.skipped[0];
}

TEST(SequenceBadFrame, UnreadablePng) {
  TempDir dir;
  writeSequence(dir.str(), 2);
  writeText(dir / "left/000000.png", "this is not an image");
  writeText(dir / "left/000001.png", "");
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  EXPECT_TRUE(all.ok.empty());
  ASSERT_EQ(all.skipped.size(), 2u);
  EXPECT_EQ(all.skipped[0], dir / "left/000000.png" + ": not a PNG image (bad signature)");
  EXPECT_EQ(all.skipped[1], dir / "left/000001.png" + ": empty file, not a PNG image");
}

TEST(SequenceBadFrame, CorruptPngDataWithIntactEnd) {
  TempDir dir;
  writeSequence(dir.str(), 1);
  const std::string victim = dir / "left/000000.png";
  std::string bytes = readText(victim);
  ASSERT_GT(bytes.size(), 100u);
  for (std::size_t i = 40; i < bytes.size() - 20; ++i) bytes[i] = static_cast<char>(0x5a);
  writeText(victim, bytes);
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  SequenceFrame f;
  EXPECT_EQ(seq->next(&f, &why), ReadStatus::Skipped);
  EXPECT_TRUE(contains(why, victim + ": corrupt PNG image")) << why;
}

TEST(SequenceBadFrame, FrameMissingFromPosesFile) {
  TempDir dir;
  writeSequence(dir.str(), 3);
  writeText(dir / "poses.csv", "frame,x,y,theta\n0,1,2,0.5\n2,0,0,0\n");
  std::string why;
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  const ReadAll all = readAll(*seq);
  ASSERT_EQ(all.ok.size(), 2u);
  EXPECT_EQ(all.ok[0].pose->r, Vec2(1, 2));
  ASSERT_EQ(all.skipped.size(), 1u);
  EXPECT_EQ(all.skipped[0],
            dir / "poses.csv" + ": no row for frame 1 (" + dir / "left/000001.png" + ")");
}

TEST(SequencePng, ReadPngChecksItsInput) {
  TempDir dir;
  std::string why;
  EXPECT_FALSE(readPng(dir / "missing.png", &why));
  EXPECT_EQ(why, dir / "missing.png" + ": cannot open image");
  const cv::Mat img = noiseImage(5, CV_16UC1);
  ASSERT_TRUE(cv::imwrite(dir / "a.png", img));
  const auto back = readPng(dir / "a.png", &why);
  ASSERT_TRUE(back) << why;
  EXPECT_TRUE(sameImage(*back, img));
}

TEST(Sequence, UnrectifiedRecordingIsRectifiedWithTheRigFilesModel) {
  // A recording of distorted cameras: rig.yaml carries the full model, the images are the warped
  // views of a rectified scene (bright squares). Reading and rectifying returns the squares to
  // their rectified positions.
  TempDir dir;
  RigFile rf;
  rf.rig.image_width = 320;
  rf.rig.image_height = 240;
  rf.rig.focal_px = 160.0 / std::tan(35.0 * kPi / 180.0);
  rf.rig.cx = 160.0;
  rf.rig.cy = 120.0;
  rf.model = test::syntheticStereoModel(rf.rig);
  std::string why;
  const auto rect = Rectifier::create(*rf.model, cv::Size(320, 240), &why);
  ASSERT_TRUE(rect) << why;
  rf.rig = rect->rectifiedRig();
  cv::Mat ideal(240, 320, CV_8UC1, cv::Scalar(20));
  const std::vector<cv::Point2d> centres{{60.5, 50.5}, {160.5, 120.5}, {250.5, 190.5}};
  for (const auto& c : centres)
    cv::rectangle(ideal, cv::Rect(int(c.x) - 5, int(c.y) - 5, 11, 11), cv::Scalar(230), cv::FILLED);
  cv::Mat raw_l, raw_r;
  test::Unrectifier(*rect).apply(ideal, ideal, &raw_l, &raw_r);
  {
    auto w = SequenceWriter::create(dir.str(), rf, nullptr, &why);
    ASSERT_TRUE(w) << why;
    ASSERT_TRUE(w->write(0, raw_l, raw_r, Pose2{}, &why)) << why;
  }
  auto seq = SequenceReader::open(dir.str(), "", &why);
  ASSERT_TRUE(seq) << why;
  ASSERT_TRUE(seq->rig().model);
  const auto rect2 = Rectifier::create(*seq->rig().model, cv::Size(320, 240), &why);
  ASSERT_TRUE(rect2) << why;
  EXPECT_DOUBLE_EQ(rect2->rectifiedRig().focal_px, rf.rig.focal_px);
  EXPECT_DOUBLE_EQ(rect2->rectifiedRig().baseline_m, rf.rig.baseline_m);
  SequenceFrame f;
  ASSERT_EQ(seq->next(&f, &why), ReadStatus::Ok) << why;
  cv::Mat l, r;
  rect2->rectify(f.left, f.right, &l, &r);
  for (const cv::Mat* img : {&l, &r})
    for (const auto& c : centres) {
      // Centroid of the bright square above the background, in nbv pixel coordinates.
      double sw = 0, su = 0, sv = 0;
      for (int v = int(c.y) - 9; v <= int(c.y) + 9; ++v)
        for (int u = int(c.x) - 9; u <= int(c.x) + 9; ++u) {
          const double wgt = std::max(0.0, double(img->at<std::uint8_t>(v, u)) - 20.0);
          sw += wgt;
          su += wgt * (u + 0.5);
          sv += wgt * (v + 0.5);
        }
      EXPECT_NEAR(su / sw, c.x, 0.1);
      EXPECT_NEAR(sv / sw, c.y, 0.1);
    }
}
