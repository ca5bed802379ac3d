// --video of run and replay, and `nbv video`: MP4 files OpenCV reads back with the right frame
// count and the annotated frames' size.
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "app/cli_fixture.hpp"

using nbv::testing::runNbv;
using nbv::testing::TempDir;
namespace fs = std::filesystem;

namespace {
struct Video {
  int frames = 0;
  cv::Size size;
};
Video readVideo(const std::string& path) {
  Video v;
  cv::VideoCapture cap(path);
  cv::Mat f;
  while (cap.read(f)) {
    ++v.frames;
    v.size = f.size();
  }
  return v;
}
/// The annotated frame's size as the video holds it (even width and height).
cv::Size evenSize(const std::string& png) {
  const cv::Mat img = cv::imread(png);
  return {img.cols & ~1, img.rows & ~1};
}
}  // namespace

TEST(VideoCommand, RunWritesEveryAnnotatedFrameAndVideoEncodesTheDump) {
  TempDir tmp;
  const std::string out = tmp / "o", mp4 = tmp / "run.mp4";
  auto r = runNbv(
      "run --steps 5 --dump-frames 1 --quiet --video " + mp4 + " --video-fps 10 --out " + out, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const cv::Size size = evenSize(out + "/frames/000000.png");
  ASSERT_GT(size.area(), 0);
  Video v = readVideo(mp4);
  EXPECT_EQ(v.frames, 5);
  EXPECT_EQ(v.size, size);
  EXPECT_NEAR(cv::VideoCapture(mp4).get(cv::CAP_PROP_FPS), 10.0, 1e-6);

  r = runNbv("video " + out + "/frames --quiet --out " + tmp / "dump.mp4", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  v = readVideo(tmp / "dump.mp4");
  EXPECT_EQ(v.frames, 5);
  EXPECT_EQ(v.size, size);

  // An existing file is refused unless --force; every N-th frame with --video-every.
  r = runNbv("video " + out + "/frames --out " + tmp / "dump.mp4", tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--out " + tmp / "dump.mp4"), std::string::npos) << r.err;
  r = runNbv("run --steps 5 --quiet --force --video " + mp4 + " --video-every 2 --out " + out, tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(readVideo(mp4).frames, 3) << "frames 0, 2 and 4";
  EXPECT_FALSE(fs::exists(out + "/frames/000000.png")) << "--force removed the old dump";
}

TEST(VideoCommand, ReplayWritesAFramePerPair) {
  TempDir tmp;
  auto r = runNbv("run --steps 3 --quiet --record " + tmp / "seq" + " --out " + tmp / "o", tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = runNbv("replay " + tmp / "seq" + " --quiet --video " + tmp / "r.mp4" + " --out " + tmp / "p",
             tmp);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Video v = readVideo(tmp / "r.mp4");
  EXPECT_EQ(v.frames, 3);
  EXPECT_GT(v.size.area(), 0);
}

TEST(VideoCommand, BadOptionsAndInputAreNamed) {
  TempDir tmp;
  auto r =
      runNbv("run --steps 2 --video " + tmp / "v.mp4" + " --video-fps 0 --out " + tmp / "o", tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--video-fps"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "v.mp4"));
  r = runNbv("video " + tmp / "nothing" + " --out " + tmp / "v.mp4", tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find(tmp / "nothing"), std::string::npos) << r.err;
  fs::create_directories(tmp / "empty");
  r = runNbv("video " + tmp / "empty" + " --out " + tmp / "v.mp4", tmp);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("no .png"), std::string::npos) << r.err;
  r = runNbv("video " + tmp / "empty", tmp);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--out"), std::string::npos) << r.err;
}
