#include "nbv/viz/video.hpp"

#include "nbv/io/atomic_file.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace nbv::viz {
namespace {
bool fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}
}  // namespace

struct VideoWriter::Impl {
  cv::VideoWriter writer;
};

std::unique_ptr<VideoWriter> VideoWriter::create(const std::string& path, double fps,
                                                 std::string* why) {
  if (path.empty()) {
    fail(why, "video: no file name given");
    return nullptr;
  }
  if (!checkReplaceable(path, why)) return nullptr;  // a FIFO, device node, symlink, folder
  if (!(fps > 0.0 && fps <= 1000.0)) {
    fail(why, "video frame rate must be in (0, 1000], got " + std::to_string(fps));
    return nullptr;
  }
  std::unique_ptr<VideoWriter> w(new VideoWriter);
  w->impl_ = std::make_unique<Impl>();
  w->path_ = path;
  w->fps_ = fps;
  return w;
}

VideoWriter::~VideoWriter() {
  if (impl_) impl_->writer.release();
}

bool VideoWriter::write(const cv::Mat& image, std::string* why) {
  if (image.empty() || image.depth() != CV_8U)
    return fail(why, path_ + ": frame " + std::to_string(frames_) + " is empty or not 8-bit");
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else if (image.channels() == 4)
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  else
    bgr = image;
  if (frames_ == 0) {
    // Even dimensions: the encoder's 4:2:0 chroma needs them.
    size_ = cv::Size(bgr.cols & ~1, bgr.rows & ~1);
    bool opened = false;
    try {
      opened = impl_->writer.open(path_, cv::CAP_FFMPEG,
                                  cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps_, size_, true);
    } catch (const cv::Exception& e) {
      return fail(why, path_ + ": cannot open the video file (" + e.what() + ")");
    }
    if (!opened) return fail(why, path_ + ": cannot open the video file for writing");
  }
  if (bgr.size() != size_) {
    cv::Mat scaled;
    cv::resize(bgr, scaled, size_, 0, 0, cv::INTER_AREA);
    bgr = scaled;
  }
  impl_->writer.write(bgr);
  ++frames_;
  return true;
}

bool VideoWriter::close(std::string* why) {
  impl_->writer.release();
  if (frames_ == 0) return fail(why, path_ + ": no frame was written");
  return true;
}

int writeVideo(const std::vector<std::string>& images, const std::string& path, double fps,
               std::string* why, const std::function<void(int, int)>& progress) {
  auto w = VideoWriter::create(path, fps, why);
  if (!w) return -1;
  const int total = static_cast<int>(images.size());
  for (int i = 0; i < total; ++i) {
    const std::string& file = images[static_cast<std::size_t>(i)];
    cv::Mat img;
    try {
      img = cv::imread(file, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      img.release();
    }
    if (img.empty()) {
      fail(why, file + ": cannot read the image");
      return -1;
    }
    if (!w->write(img, why)) return -1;
    if (progress) progress(i + 1, total);
  }
  if (!w->close(why)) return -1;
  return w->frames();
}

}  // namespace nbv::viz
