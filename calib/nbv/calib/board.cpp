#include "nbv/calib/board.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace nbv::calib {
namespace {

// tag36h11 geometry: 10 x 10 cells, the inner 8 x 8 (the black border and its 6 x 6 data bits)
// span the library's tag size.
constexpr int kTagTotalCells = 10;
constexpr int kTagBorderCells = 8;

// RAII over the AprilTag C library: the detector owns nothing of the family, so both are kept
// and destroyed here (detector first).
class AprilTagDetector {
 public:
  explicit AprilTagDetector(float quad_decimate)
      : family_(tag36h11_create()), detector_(apriltag_detector_create()) {
    apriltag_detector_add_family(detector_, family_);
    detector_->quad_decimate = quad_decimate;
    detector_->nthreads = 1;
    detector_->refine_edges = true;
  }
  ~AprilTagDetector() {
    apriltag_detector_destroy(detector_);
    tag36h11_destroy(family_);
  }
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  struct Tag {
    int id;
    int hamming;
    cv::Point2d corners[4];  // library convention: pixel centres at i + 0.5
  };
  /// gray: CV_8UC1, continuous or not (the view uses its step as stride).
  std::vector<Tag> detect(const cv::Mat& gray) const {
    image_u8_t view{gray.cols, gray.rows, static_cast<int32_t>(gray.step), gray.data};
    zarray_t* dets = apriltag_detector_detect(detector_, &view);
    std::vector<Tag> out;
    for (int i = 0; i < zarray_size(dets); ++i) {
      apriltag_detection_t* det = nullptr;
      zarray_get(dets, i, &det);
      Tag t{det->id, det->hamming, {}};
      for (int k = 0; k < 4; ++k) t.corners[k] = cv::Point2d(det->p[k][0], det->p[k][1]);
      out.push_back(t);
    }
    apriltag_detections_destroy(dets);
    return out;
  }

  /// The tag's bitmap (kTagTotalCells square, 0 black / 255 white), row-major.
  std::vector<uint8_t> bitmap(int id) const {
    image_u8_t* im = apriltag_to_image(family_, id);
    std::vector<uint8_t> bits(static_cast<size_t>(im->width * im->height));
    for (int y = 0; y < im->height; ++y)
      for (int x = 0; x < im->width; ++x)
        bits[static_cast<size_t>(y * im->width + x)] = im->buf[y * im->stride + x];
    // image_u8_destroy lives in libapriltag-utils, which the pkg-config target does not link;
    // it is exactly free(buf) + free(im) of the calloc'ed image.
    std::free(im->buf);
    std::free(im);
    return bits;
  }
  void setQuadDecimate(float d) { detector_->quad_decimate = d; }

 private:
  apriltag_family_t* family_;
  apriltag_detector_t* detector_;
};

int tag36h11Count() {
  static const int n = [] {
    apriltag_family_t* f = tag36h11_create();
    const int count = static_cast<int>(f->ncodes);
    tag36h11_destroy(f);
    return count;
  }();
  return n;
}

cv::Mat toGray(const cv::Mat& image) {
  if (image.channels() == 1) return image;
  cv::Mat gray;
  cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return gray;
}

// Fills the board-frame quad `corners` (in order) through to_image; skipped when a vertex does
// not project. 8 bits of sub-pixel precision.
void fillQuad(cv::Mat& image, const cv::Point2d (&corners)[4], const BoardToImage& to_image,
              uint8_t value) {
  constexpr int kShift = 8;
  cv::Point pts[4];
  for (int k = 0; k < 4; ++k) {
    cv::Point2d px;
    if (!to_image(corners[k], &px)) return;
    if (!std::isfinite(px.x) || !std::isfinite(px.y) || std::abs(px.x) > 1e6 ||
        std::abs(px.y) > 1e6)
      return;
    pts[k] = cv::Point(static_cast<int>(std::lround(px.x * (1 << kShift))),
                       static_cast<int>(std::lround(px.y * (1 << kShift))));
  }
  cv::fillConvexPoly(image, pts, 4, cv::Scalar(value), cv::LINE_8, kShift);
}

void fillRect(cv::Mat& image, double x0, double y0, double x1, double y1,
              const BoardToImage& to_image, uint8_t value) {
  const cv::Point2d q[4] = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  fillQuad(image, q, to_image, value);
}

}  // namespace

std::optional<BoardType> parseBoardType(const std::string& name) {
  if (name == "chessboard") return BoardType::Chessboard;
  if (name == "apriltag" || name == "aprilgrid") return BoardType::AprilGrid;
  return std::nullopt;
}

const char* boardTypeName(BoardType type) {
  return type == BoardType::Chessboard ? "chessboard" : "apriltag";
}

bool BoardSpec::isValid(std::string* why) const {
  auto fail = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (type == BoardType::Chessboard) {
    if (cols < 2 || rows < 2)
      return fail("chessboard needs at least 2 x 2 inner corners (cols " + std::to_string(cols) +
                  ", rows " + std::to_string(rows) + ")");
    if (!(square_m > 0.0) || !std::isfinite(square_m))
      return fail("square size must be positive (got " + std::to_string(square_m) + ")");
    return true;
  }
  if (cols < 1 || rows < 1)
    return fail("AprilTag grid needs at least 1 x 1 tags (cols " + std::to_string(cols) +
                ", rows " + std::to_string(rows) + ")");
  if (!(tag_size_m > 0.0) || !std::isfinite(tag_size_m))
    return fail("tag size must be positive (got " + std::to_string(tag_size_m) + ")");
  if (!(spacing_m >= tag_size_m / kTagBorderCells) || !std::isfinite(spacing_m))
    return fail(
        "tag spacing " + std::to_string(spacing_m) +
        " m is below one bit (tag size / 8 = " + std::to_string(tag_size_m / kTagBorderCells) +
        " m): neighbouring tags would lose their white border");
  if (first_id < 0 || first_id + cols * rows > tag36h11Count())
    return fail("tag ids " + std::to_string(first_id) + ".." +
                std::to_string(first_id + cols * rows - 1) + " exceed tag36h11's " +
                std::to_string(tag36h11Count()) + " codes");
  return true;
}

int BoardSpec::pointCount() const {
  return type == BoardType::Chessboard ? cols * rows : 4 * cols * rows;
}

cv::Point3f BoardSpec::point(int index) const {
  if (type == BoardType::Chessboard) {
    const int c = index % cols, r = index / cols;
    return {static_cast<float>(c * square_m), static_cast<float>(r * square_m), 0.0f};
  }
  // The AprilTag library reports the corners of the ideal tag (-1, 1), (1, 1), (1, -1), (-1, -1)
  // where the ideal tag's x runs along the bitmap's columns and y along its rows: bottom-left,
  // bottom-right, top-right, top-left of the printed tag (board Y points down).
  const int tag = index / 4, k = index % 4;
  const int c = tag % cols, r = tag / cols;
  const double pitch = tag_size_m + spacing_m;
  const double x0 = c * pitch, y0 = r * pitch, s = tag_size_m;
  const double xs[4] = {x0, x0 + s, x0 + s, x0};
  const double ys[4] = {y0 + s, y0 + s, y0, y0};
  return {static_cast<float>(xs[k]), static_cast<float>(ys[k]), 0.0f};
}

std::string BoardSpec::describe() const {
  if (type == BoardType::Chessboard)
    return "chessboard " + std::to_string(cols) + "x" + std::to_string(rows) +
           " inner corners, square " + std::to_string(square_m) + " m";
  return "AprilTag grid tag36h11 " + std::to_string(cols) + "x" + std::to_string(rows) +
         " tags, ids from " + std::to_string(first_id) + ", tag " + std::to_string(tag_size_m) +
         " m, spacing " + std::to_string(spacing_m) + " m";
}

cv::Rect2d BoardSpec::printedArea() const {
  if (type == BoardType::Chessboard) {
    // squares span [-square, cols * square]; one more square of white margin around them
    return {-2.0 * square_m, -2.0 * square_m, (cols + 3) * square_m, (rows + 3) * square_m};
  }
  const double pitch = tag_size_m + spacing_m;
  const double margin = std::max(spacing_m, 2.0 * tag_size_m / kTagBorderCells);
  return {-margin, -margin, cols * pitch - spacing_m + 2.0 * margin,
          rows * pitch - spacing_m + 2.0 * margin};
}

void drawBoard(cv::Mat& image, const BoardSpec& board, const BoardToImage& to_image) {
  const cv::Rect2d a = board.printedArea();
  fillRect(image, a.x, a.y, a.x + a.width, a.y + a.height, to_image, 255);
  if (board.type == BoardType::Chessboard) {
    const double s = board.square_m;
    for (int r = -1; r < board.rows; ++r)
      for (int c = -1; c < board.cols; ++c)
        if (((r + c) & 1) == 0)  // square (-1, -1), the top-left one, is black
          fillRect(image, c * s, r * s, (c + 1) * s, (r + 1) * s, to_image, 0);
    return;
  }
  static const AprilTagDetector family(1.0f);
  const double pitch = board.tag_size_m + board.spacing_m;
  const double bit = board.tag_size_m / kTagBorderCells;
  const int border = (kTagTotalCells - kTagBorderCells) / 2;
  // White data cells are grown by a tiny fraction of a bit so that neighbours leave no seam;
  // the black square's outer edges (the detected corners) stay exact.
  const double grow = 1e-3 * bit;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c < board.cols; ++c) {
      const double x0 = c * pitch, y0 = r * pitch;
      fillRect(image, x0, y0, x0 + board.tag_size_m, y0 + board.tag_size_m, to_image, 0);
      const std::vector<uint8_t> bits = family.bitmap(board.first_id + r * board.cols + c);
      for (int by = border; by < kTagTotalCells - border; ++by)
        for (int bx = border; bx < kTagTotalCells - border; ++bx) {
          if (bits[static_cast<size_t>(by * kTagTotalCells + bx)] < 128) continue;
          const double cx0 = x0 + (bx - border) * bit, cy0 = y0 + (by - border) * bit;
          fillRect(image, cx0 - grow, cy0 - grow, cx0 + bit + grow, cy0 + bit + grow, to_image,
                   255);
        }
    }
}

cv::Mat renderBoardFace(const BoardSpec& board, double px_per_m) {
  constexpr int kSuper = 4;
  const cv::Rect2d a = board.printedArea();
  const cv::Size size(static_cast<int>(std::ceil(a.width * px_per_m)),
                      static_cast<int>(std::ceil(a.height * px_per_m)));
  cv::Mat hi(size * kSuper, CV_8UC1, cv::Scalar(255));
  const double scale = px_per_m * kSuper;
  drawBoard(hi, board, [&](const cv::Point2d& p, cv::Point2d* px) {
    // continuous coordinate (pixel i covers [i, i+1)) minus 0.5: OpenCV's convention
    *px = cv::Point2d((p.x - a.x) * scale - 0.5, (p.y - a.y) * scale - 0.5);
    return true;
  });
  cv::Mat out;
  cv::resize(hi, out, size, 0, 0, cv::INTER_AREA);
  return out;
}

std::optional<BoardDetection> detectBoard(const cv::Mat& image, const BoardSpec& board,
                                          const DetectOptions& options, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<BoardDetection> {
    if (why) *why = what;
    return std::nullopt;
  };
  if (image.empty()) return fail("empty image");
  if (image.depth() != CV_8U) return fail("image is not 8-bit");
  const cv::Mat gray = toGray(image);
  BoardDetection out;
  if (board.type == BoardType::Chessboard) {
    const cv::Size pattern(board.cols, board.rows);
    std::vector<cv::Point2f> corners;
    bool found = false;
    for (int scale = 1; scale <= (options.try_upscale ? 2 : 1) && !found; ++scale) {
      cv::Mat scaled = gray;
      if (scale > 1) cv::resize(gray, scaled, cv::Size(), scale, scale, cv::INTER_LINEAR_EXACT);
      found = cv::findChessboardCorners(
          scaled, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
      if (found && scale > 1)
        for (auto& p : corners) p *= 1.0f / static_cast<float>(scale);
    }
    if (!found)
      return fail("no " + std::to_string(board.cols) + "x" + std::to_string(board.rows) +
                  " chessboard found");
    const int w = options.subpix_half_window;
    cv::cornerSubPix(gray, corners, cv::Size(w, w), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
    out.image_points = corners;
    for (int i = 0; i < board.pointCount(); ++i) out.ids.push_back(i);
    return out;
  }
  static thread_local std::unique_ptr<AprilTagDetector> detector;
  if (!detector) detector = std::make_unique<AprilTagDetector>(options.quad_decimate);
  detector->setQuadDecimate(options.quad_decimate);
  const int ntags = board.cols * board.rows;
  std::vector<bool> seen(static_cast<size_t>(ntags), false);
  for (const auto& tag : detector->detect(gray)) {
    const int index = tag.id - board.first_id;
    if (index < 0 || index >= ntags || seen[static_cast<size_t>(index)]) continue;
    seen[static_cast<size_t>(index)] = true;
    ++out.tags;
    for (int k = 0; k < 4; ++k) {
      out.ids.push_back(4 * index + k);
      // AprilTag reports pixel centres at i + 0.5; calib3d wants them at i.
      out.image_points.emplace_back(static_cast<float>(tag.corners[k].x - 0.5),
                                    static_cast<float>(tag.corners[k].y - 0.5));
    }
  }
  if (out.tags < std::max(1, options.min_tags))
    return fail(out.tags == 0
                    ? "no tag of the grid (tag36h11 ids " + std::to_string(board.first_id) + ".." +
                          std::to_string(board.first_id + ntags - 1) + ") found"
                    : "only " + std::to_string(out.tags) + " tags found (need " +
                          std::to_string(options.min_tags) + ")");
  return out;
}

}  // namespace nbv::calib
