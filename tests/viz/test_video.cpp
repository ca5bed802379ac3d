// viz::VideoWriter and viz::writeVideo: what OpenCV reads back is what was written.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "nbv/viz/video.hpp"

namespace nbv::viz {
namespace {
namespace fs = std::filesystem;

std::string tempPath(const std::string& name) {
  return (fs::path(::testing::TempDir()) / ("nbv_video_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

/// A frame whose content says its index: a white bar whose width grows with i.
cv::Mat frame(int i, cv::Size size) {
  cv::Mat img(size, CV_8UC3, cv::Scalar(40, 40, 40));
  cv::rectangle(img, cv::Rect(0, 0, 10 + 20 * i, size.height / 2), cv::Scalar(255, 255, 255),
                cv::FILLED);
  return img;
}

struct ReadBack {
  int frames = 0;
  cv::Size size;
  std::vector<double> white;  ///< mean of the top half per frame
};
ReadBack readBack(const std::string& path) {
  ReadBack r;
  cv::VideoCapture cap(path);
  cv::Mat f;
  while (cap.read(f)) {
    ++r.frames;
    r.size = f.size();
    r.white.push_back(cv::mean(f(cv::Rect(0, 0, f.cols, f.rows / 2)))[0]);
  }
  return r;
}

TEST(Video, OpenCVReadsBackEveryFrameInOrderAtItsSize) {
  const std::string path = tempPath("a.mp4");
  std::string why;
  auto w = VideoWriter::create(path, 12.0, &why);
  ASSERT_TRUE(w) << why;
  for (int i = 0; i < 7; ++i) ASSERT_TRUE(w->write(frame(i, {320, 240}), &why)) << why;
  ASSERT_TRUE(w->close(&why)) << why;
  EXPECT_EQ(w->frames(), 7);
  const ReadBack r = readBack(path);
  EXPECT_EQ(r.frames, 7);
  EXPECT_EQ(r.size, cv::Size(320, 240));
  for (std::size_t i = 1; i < r.white.size(); ++i) EXPECT_GT(r.white[i], r.white[i - 1]) << i;
  EXPECT_NEAR(cv::VideoCapture(path).get(cv::CAP_PROP_FPS), 12.0, 1e-6);
  fs::remove(path);
}

TEST(Video, OddSizesAreMadeEvenAndLaterFramesScaledToTheFirst) {
  const std::string path = tempPath("b.mp4");
  std::string why;
  auto w = VideoWriter::create(path, 30.0, &why);
  ASSERT_TRUE(w) << why;
  ASSERT_TRUE(w->write(frame(0, {321, 241}), &why)) << why;
  cv::Mat gray;
  cv::cvtColor(frame(1, {640, 480}), gray, cv::COLOR_BGR2GRAY);
  ASSERT_TRUE(w->write(gray, &why)) << why;
  ASSERT_TRUE(w->close(&why)) << why;
  const ReadBack r = readBack(path);
  EXPECT_EQ(r.frames, 2);
  EXPECT_EQ(r.size, cv::Size(320, 240));
  fs::remove(path);
}

TEST(Video, ErrorsNameTheFileOrValue) {
  std::string why;
  EXPECT_FALSE(VideoWriter::create(tempPath("c.mp4"), 0.0, &why));
  EXPECT_NE(why.find("frame rate"), std::string::npos) << why;
  const std::string bad = tempPath("no-such-folder") + "/v.mp4";
  auto w = VideoWriter::create(bad, 10.0, &why);
  ASSERT_TRUE(w);
  EXPECT_FALSE(w->write(frame(0, {64, 48}), &why));
  EXPECT_NE(why.find(bad), std::string::npos) << why;
  auto empty = VideoWriter::create(tempPath("d.mp4"), 10.0, &why);
  EXPECT_FALSE(empty->write(cv::Mat(), &why));
  EXPECT_FALSE(empty->close(&why)) << "a video without frames is an error";
  EXPECT_NE(why.find("no frame"), std::string::npos) << why;
}

TEST(Video, WriteVideoEncodesImagesInOrderAndNamesAnUnreadableOne) {
  std::vector<std::string> pngs;
  for (int i = 0; i < 4; ++i) {
    pngs.push_back(tempPath("f" + std::to_string(i) + ".png"));
    ASSERT_TRUE(cv::imwrite(pngs.back(), frame(i, {200, 100})));
  }
  const std::string path = tempPath("e.mp4");
  std::string why;
  int calls = 0;
  EXPECT_EQ(writeVideo(pngs, path, 5.0, &why, [&](int, int) { ++calls; }), 4) << why;
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(readBack(path).frames, 4);
  pngs.push_back(tempPath("missing.png"));
  EXPECT_EQ(writeVideo(pngs, path, 5.0, &why), -1);
  EXPECT_NE(why.find("missing.png"), std::string::npos) << why;
  for (const auto& p : pngs) fs::remove(p);
  fs::remove(path);
}

}  // namespace
}  // namespace nbv::viz
