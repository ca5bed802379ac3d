#include "nbv/calib/board.hpp"

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_family.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

namespace nbv::calib {
namespace {

// tag36h11 geometry: 10 x 10 cells, the inner 8 x 8 (the black border and its 6 x 6 data bits)
// span the library's tag size.
constexpr int kTagTotalCells = 10;
constexpr int kTagBorderCells = 8;

// The board's tags are tag36h11 (created once).
const TagFamily& tag36h11() {
  static const std::unique_ptr<TagFamily> family = TagFamily::create("tag36h11", nullptr);
  return *family;
}

// The detector for `quad_decimate`, one per thread and value (a detector serializes its calls).
// The settings are the C library's defaults apart from the decimation and refine_edges: no
// blur, 2 bits corrected.
const AprilTagDetector& boardDetector(float quad_decimate) {
  static thread_local std::map<float, std::unique_ptr<AprilTagDetector>> detectors;
  std::unique_ptr<AprilTagDetector>& d = detectors[quad_decimate];
  if (!d) {
    DetectorOptions o;
    o.family = "tag36h11";
    o.decimate = quad_decimate;
    o.threads = 1;
    o.refine_edges = true;
    o.sharpening = 0.25;
    o.blur_sigma = 0.0;
    o.max_hamming = 2;
    d = AprilTagDetector::create(o, nullptr);
  }
  return *d;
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
  if (first_id < 0 || first_id + cols * rows > tag36h11().count())
    return fail("tag ids " + std::to_string(first_id) + ".." +
                std::to_string(first_id + cols * rows - 1) + " exceed tag36h11's " +
                std::to_string(tag36h11().count()) + " codes");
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
      const cv::Mat bits = tag36h11().bitmap(board.first_id + r * board.cols + c);
      for (int by = border; by < kTagTotalCells - border; ++by)
        for (int bx = border; bx < kTagTotalCells - border; ++bx) {
          if (bits.at<uint8_t>(by, bx) < 128) continue;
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
  if (board.type != BoardType::Chessboard && !(options.quad_decimate >= 1.0f))
    return fail("quad decimate must be >= 1");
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
  const int ntags = board.cols * board.rows;
  std::vector<bool> seen(static_cast<size_t>(ntags), false);
  for (const auto& tag : boardDetector(options.quad_decimate).detect(gray)) {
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
