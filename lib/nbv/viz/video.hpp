// Video output of the annotated frames (OpenCV VideoWriter, MPEG-4 in an .mp4 container).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace nbv::viz {

/// Frame sides MPEG-4 Part 2 encodes (FFmpeg's mpeg4: 13-bit dimensions; nbv writes even sides,
/// an odd last row or column is dropped, so 2..8191 px per side are taken).
constexpr int kMinVideoSide = 2, kMaxVideoSide = 8191;
/// False with *why = "a frame of WxH px ...: MPEG-4 encodes ..." when a frame of `size` cannot
/// be encoded (checked before the encoder is opened: its own failure names no cause).
bool checkVideoFrameSize(cv::Size size, std::string* why);

/// Writes frames to a video file at a fixed frame rate. The file is opened at the first frame,
/// whose size every later frame is scaled to. The codec is MPEG-4 Part 2 ('mp4v'), which
/// OpenCV's FFmpeg backend always has; the container follows the extension (.mp4, .avi, ...).
class VideoWriter {
 public:
  /// nullptr with *why when fps is not in (0, 1000] or path is empty or names an existing file
  /// that is not a regular file (checkReplaceable: a FIFO, device node, symlink or folder).
  static std::unique_ptr<VideoWriter> create(const std::string& path, double fps,
                                             std::string* why = nullptr);
  ~VideoWriter();
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  /// Appends one 8-bit image (gray, BGR or BGRA). False with *why naming the file when the image
  /// is empty or the file cannot be opened.
  bool write(const cv::Mat& image, std::string* why = nullptr);
  /// Finishes the file (also done by the destructor). False with *why when nothing was written.
  bool close(std::string* why = nullptr);
  int frames() const { return frames_; }
  cv::Size size() const { return size_; }
  double fps() const { return fps_; }
  const std::string& path() const { return path_; }

 private:
  VideoWriter() = default;
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::string path_;
  double fps_ = 0;
  int frames_ = 0;
  cv::Size size_;
};

/// Encodes the images (in the given order, read by the one image reader) into a video; returns
/// the frames written, or -1 with *why naming the image or video file at fault (a frame whose
/// size differs from the first's is refused), -2 when *stop was set. The video is written to a
/// unique temporary sibling renamed over `path` at the end: on any failure or stop `path` is
/// left as it was. progress (optional) gets (done, total).
int writeVideo(const std::vector<std::string>& images, const std::string& path, double fps,
               std::string* why = nullptr,
               const std::function<void(int done, int total)>& progress = {},
               const std::atomic<bool>* stop = nullptr);

}  // namespace nbv::viz
