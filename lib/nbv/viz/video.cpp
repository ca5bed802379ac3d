#include "nbv/viz/video.hpp"

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/image_file.hpp"

#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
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
    std::string bad;
    if (!checkVideoFrameSize(bgr.size(), &bad)) return fail(why, path_ + ": " + bad);
    // Even dimensions: the encoder's 4:2:0 chroma needs them.
    size_ = cv::Size(bgr.cols & ~1, bgr.rows & ~1);
    bool opened = false;
    try {
      opened = impl_->writer.open(path_, cv::CAP_FFMPEG,
                                  cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps_, size_, true);
    } catch (const cv::Exception& e) {
      return fail(why, path_ + ": cannot open the video file (" + e.what() + ")");
    }
    if (!opened) {
      // The folder was writable (the caller checked or created it): what failed is the encoder.
      const std::string dir = std::filesystem::path(path_).parent_path().string();
      if (::access(dir.empty() ? "." : dir.c_str(), W_OK) == 0)
        return fail(why, path_ + ": the MPEG-4 encoder could not be opened for frames of " +
                             std::to_string(size_.width) + "x" + std::to_string(size_.height) +
                             " px (FFmpeg's message above says why)");
      return fail(why, path_ + ": cannot open the video file for writing");
    }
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

bool checkVideoFrameSize(cv::Size size, std::string* why) {
  if (size.width >= kMinVideoSide && size.height >= kMinVideoSide && size.width <= kMaxVideoSide &&
      size.height <= kMaxVideoSide)
    return true;
  return fail(why, "a frame of " + std::to_string(size.width) + "x" + std::to_string(size.height) +
                       " px; MPEG-4 encodes frames of " + std::to_string(kMinVideoSide) + ".." +
                       std::to_string(kMaxVideoSide) + " px per side");
}

bool VideoWriter::close(std::string* why) {
  impl_->writer.release();
  if (frames_ == 0) return fail(why, path_ + ": no frame was written");
  return true;
}

int writeVideo(const std::vector<std::string>& images, const std::string& path, double fps,
               std::string* why, const std::function<void(int, int)>& progress,
               const std::atomic<bool>* stop) {
  namespace fs = std::filesystem;
  if (!checkReplaceable(path, why)) return -1;
  // Written to a unique temporary sibling (same extension: it picks the container) and renamed
  // over `path` only when complete: an error or a signal leaves the previous file as it was.
  const fs::path target(path);
  const fs::path dir = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  std::string tmpl = (dir / ("." + target.stem().string() + ".part-XXXXXX")).string();
  std::vector<char> name(tmpl.begin(), tmpl.end());
  name.push_back('\0');
  const int fd = ::mkstemp(name.data());
  if (fd < 0) {
    fail(why, path + ": cannot create a temporary file next to it (" + std::strerror(errno) + ")");
    return -1;
  }
  ::close(fd);
  const std::string part_base(name.data());
  const std::string part = part_base + target.extension().string();
  std::error_code ec;
  fs::rename(part_base, part, ec);
  const std::string& tmp = ec ? part_base : part;
  auto discard = [&] {
    std::error_code rm;
    fs::remove(tmp, rm);
    fs::remove(part_base, rm);
    return -1;
  };
  auto w = VideoWriter::create(tmp, fps, why);
  if (!w) return discard();
  const int total = static_cast<int>(images.size());
  cv::Size first;
  for (int i = 0; i < total; ++i) {
    if (stop && stop->load()) {
      fail(why, path + ": interrupted after " + std::to_string(i) + " of " + std::to_string(total) +
                    " frames; nothing written");
      w.reset();
      return discard() - 1;  // -2: interrupted
    }
    const std::string& file = images[static_cast<std::size_t>(i)];
    std::string bad;
    const auto read = readImage(file, &bad, cv::IMREAD_COLOR);
    if (!read) {
      fail(why, bad);
      w.reset();
      return discard();
    }
    const cv::Mat& img = *read;
    if (i == 0) {
      first = img.size();
      // The first frame's size is the video's: named here, with the frame, before the encoder.
      std::string size_bad;
      if (!checkVideoFrameSize(first, &size_bad)) {
        fail(why, file + ": " + size_bad + " (the video's size is the first frame's)");
        w.reset();
        return discard();
      }
    }
    if (img.size() != first) {
      fail(why, file + ": the frame is " + std::to_string(img.cols) + "x" +
                    std::to_string(img.rows) + " px, the first frame (" + images.front() + ") " +
                    std::to_string(first.width) + "x" + std::to_string(first.height) +
                    "; a video's frames must have one size");
      w.reset();
      return discard();
    }
    if (!w->write(img, why)) {
      if (why) {
        const std::size_t at = why->find(tmp);
        if (at != std::string::npos) why->replace(at, tmp.size(), path);
      }
      w.reset();
      return discard();
    }
    if (progress) progress(i + 1, total);
  }
  if (!w->close(why)) {
    w.reset();
    return discard();
  }
  const int frames = w->frames();
  w.reset();
  // mkstemp makes it 0600: the video gets the mode a plain new file would have.
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tmp.c_str(), static_cast<mode_t>(0666 & ~mask));
  fs::rename(tmp, path, ec);
  if (ec) {
    fail(why, path + ": cannot move the finished video into place (" + ec.message() + ")");
    return discard();
  }
  return frames;
}

}  // namespace nbv::viz
