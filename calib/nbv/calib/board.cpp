#include "nbv/calib/board.hpp"

#include "nbv/io/yaml_reader.hpp"

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_family.hpp"

#include <yaml-cpp/yaml.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>

namespace nbv::calib {
namespace {

// The family of a board's tags (created once per family and border; never null for a board
// that isValid()). Tag geometry: totalWidth() cells, the inner widthAtBorder() (the black border
// and the data bits) span the library's tag size.
const TagFamily* boardFamily(const std::string& name, int border_bits) {
  static std::mutex mutex;
  static std::map<std::pair<std::string, int>, std::unique_ptr<TagFamily>> families;
  std::lock_guard<std::mutex> lock(mutex);
  std::unique_ptr<TagFamily>& f = families[{name, border_bits}];
  if (!f) f = TagFamily::create(name, border_bits, nullptr);
  return f.get();
}

// The detector for a family, border and `quad_decimate`, one per thread and value (a detector
// serializes its calls). The settings are the C library's defaults apart from the decimation
// and refine_edges: no blur, 2 bits corrected.
const AprilTagDetector& boardDetector(const BoardSpec& board, float quad_decimate) {
  static thread_local std::map<std::tuple<float, std::string, int>,
                               std::unique_ptr<AprilTagDetector>>
      detectors;
  std::unique_ptr<AprilTagDetector>& d =
      detectors[{quad_decimate, board.family, board.border_bits}];
  if (!d) {
    DetectorOptions o;
    o.family = board.family;
    o.border_bits = board.border_bits;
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

// A quad the library fitted around a tag and a touching corner square decodes too, with a
// corner off by up to a corner square's diagonal. Such tags are left out: with 4 tags or more, a
// homography of the board plane (RANSAC, 3 px) is fitted to every corner, and a tag with a
// corner off it is dropped (with lens distortion, a good tag far out may go too; fewer points,
// never wrong ones).
void dropInconsistentTags(const BoardSpec& board, BoardDetection* det) {
  if (det->tags < 4) return;
  std::vector<cv::Point2f> plane;
  for (int id : det->ids) {
    const cv::Point3f p = board.point(id);
    plane.emplace_back(p.x, p.y);
  }
  std::vector<unsigned char> inlier;
  const cv::Mat H = cv::findHomography(plane, det->image_points, cv::RANSAC, 3.0, inlier);
  if (H.empty()) return;
  BoardDetection kept;
  for (std::size_t t = 0; t + 3 < det->ids.size(); t += 4) {
    if (!(inlier[t] && inlier[t + 1] && inlier[t + 2] && inlier[t + 3])) continue;
    ++kept.tags;
    for (std::size_t k = t; k < t + 4; ++k) {
      kept.ids.push_back(det->ids[k]);
      kept.image_points.push_back(det->image_points[k]);
    }
  }
  *det = kept;
}

// Moves each tag's corners to the X-junction nearby (cornerSubPix, window a sixth of the tag's
// side, at most the corner squares' half width) in the library's pixel convention.
void refineKalibrCorners(const cv::Mat& gray, const BoardSpec& board,
                         std::vector<TagDetection>* tags) {
  for (TagDetection& t : *tags) {
    double side = 0.0;
    for (int k = 0; k < 4; ++k) side += 0.25 * cv::norm(t.corners[k] - t.corners[(k + 1) % 4]);
    const double half = std::min(side / 6.0, 0.5 * side * board.spacing_m / board.tag_size_m);
    const int w = static_cast<int>(std::floor(half));
    if (w < 2) continue;
    std::vector<cv::Point2f> pts;
    for (const auto& c : t.corners)
      pts.emplace_back(static_cast<float>(c.x - 0.5), static_cast<float>(c.y - 0.5));
    cv::cornerSubPix(gray, pts, cv::Size(w, w), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 30, 0.01));
    for (int k = 0; k < 4; ++k) t.corners[k] = cv::Point2d(pts[k].x + 0.5, pts[k].y + 0.5);
  }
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
  if (name == "apriltag") return BoardType::AprilGrid;
  if (name == "aprilgrid") return BoardType::KalibrGrid;
  return std::nullopt;
}

const char* boardTypeName(BoardType type) {
  switch (type) {
    case BoardType::Chessboard:
      return "chessboard";
    case BoardType::AprilGrid:
      return "apriltag";
    case BoardType::KalibrGrid:
      return "aprilgrid";
  }
  return "?";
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
  std::string bad;
  if (!checkTagBorder(family, border_bits, &bad)) return fail(bad);
  const TagFamily& f = *boardFamily(family, border_bits);
  const double bit = tag_size_m / f.widthAtBorder();
  if (!(spacing_m >= bit) || !std::isfinite(spacing_m))
    return fail("tag spacing " + std::to_string(spacing_m) + " m is below one bit (tag size / " +
                std::to_string(f.widthAtBorder()) + " = " + std::to_string(bit) +
                " m): neighbouring tags would lose their white border");
  if (first_id < 0 || first_id + cols * rows > f.count())
    return fail("tag ids " + std::to_string(first_id) + ".." +
                std::to_string(first_id + cols * rows - 1) + " exceed " + family + "'s " +
                std::to_string(f.count()) + " codes");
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
  const double x0 = c * pitch, s = tag_size_m;
  const double y0 = (type == BoardType::KalibrGrid ? rows - 1 - r : r) * pitch;
  const double xs[4] = {x0, x0 + s, x0 + s, x0};
  const double ys[4] = {y0 + s, y0 + s, y0, y0};
  return {static_cast<float>(xs[k]), static_cast<float>(ys[k]), 0.0f};
}

std::string BoardSpec::describe() const {
  if (type == BoardType::Chessboard)
    return "chessboard " + std::to_string(cols) + "x" + std::to_string(rows) +
           " inner corners, square " + std::to_string(square_m) + " m";
  const std::string border =
      border_bits == 1 ? "" : " (" + std::to_string(border_bits) + "-bit border)";
  return std::string(type == BoardType::KalibrGrid ? "Kalibr aprilgrid " : "AprilTag grid ") +
         family + border + " " + std::to_string(cols) + "x" + std::to_string(rows) +
         " tags, ids from " + std::to_string(first_id) + ", tag " + std::to_string(tag_size_m) +
         " m, spacing " + std::to_string(spacing_m) + " m";
}

cv::Rect2d BoardSpec::printedArea() const {
  if (type == BoardType::Chessboard) {
    // squares span [-square, cols * square]; one more square of white margin around them
    return {-2.0 * square_m, -2.0 * square_m, (cols + 3) * square_m, (rows + 3) * square_m};
  }
  const double pitch = tag_size_m + spacing_m;
  // Kalibr's corner squares reach one spacing beyond the tags; a white margin of one more.
  const double bit = tag_size_m / boardFamily(family, border_bits)->widthAtBorder();
  const double margin =
      type == BoardType::KalibrGrid ? 2.0 * spacing_m : std::max(spacing_m, 2.0 * bit);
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
  const TagFamily& family = *boardFamily(board.family, board.border_bits);
  const double pitch = board.tag_size_m + board.spacing_m;
  const int cells = family.widthAtBorder();
  const double bit = board.tag_size_m / cells;
  const int ring = (family.totalWidth() - cells) / 2;  // the bitmap's outer white ring
  if (board.type == BoardType::KalibrGrid)
    for (int r = 0; r <= board.rows; ++r)
      for (int c = 0; c <= board.cols; ++c)
        fillRect(image, c * pitch - board.spacing_m, r * pitch - board.spacing_m, c * pitch,
                 r * pitch, to_image, 0);
  // White data cells are grown by a tiny fraction of a bit so that neighbours leave no seam;
  // the black square's outer edges (the detected corners) stay exact.
  const double grow = 1e-3 * bit;
  for (int tag = 0; tag < board.cols * board.rows; ++tag) {
    const cv::Point3f top_left = board.point(4 * tag + 3);  // corner k = 3: top-left
    const double x0 = top_left.x, y0 = top_left.y;
    fillRect(image, x0, y0, x0 + board.tag_size_m, y0 + board.tag_size_m, to_image, 0);
    const cv::Mat bits = family.bitmap(board.first_id + tag);
    for (int by = ring; by < ring + cells; ++by)
      for (int bx = ring; bx < ring + cells; ++bx) {
        if (bits.at<uint8_t>(by, bx) < 128) continue;
        const double cx0 = x0 + (bx - ring) * bit, cy0 = y0 + (by - ring) * bit;
        fillRect(image, cx0 - grow, cy0 - grow, cx0 + bit + grow, cy0 + bit + grow, to_image, 255);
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
  // Kalibr's corner squares touch the tags' corners, so the black border of a tag joins them
  // into one region that is no quad. Its tags are looked for on the image with the black eroded
  // by one pixel (a 3 x 3 grey dilation), which cuts those touching corners, and at half
  // resolution too; their corners, X-junctions of the tag and a corner square, are then refined
  // on the image itself with cornerSubPix.
  std::vector<TagDetection> tags;
  if (board.type == BoardType::KalibrGrid) {
    cv::Mat cut;
    cv::dilate(gray, cut, cv::getStructuringElement(cv::MORPH_RECT, cv::Size(3, 3)));
    for (float q : {options.quad_decimate, 2.0f * options.quad_decimate}) {
      const auto found = boardDetector(board, q).detect(cut);
      tags.insert(tags.end(), found.begin(), found.end());
    }
    refineKalibrCorners(gray, board, &tags);
  } else {
    tags = boardDetector(board, options.quad_decimate).detect(gray);
  }
  for (const auto& tag : tags) {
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
  if (board.type == BoardType::KalibrGrid) dropInconsistentTags(board, &out);
  if (out.tags < std::max(1, options.min_tags))
    return fail(out.tags == 0 ? "no tag of the grid (" + board.family + " ids " +
                                    std::to_string(board.first_id) + ".." +
                                    std::to_string(board.first_id + ntags - 1) + ", " +
                                    std::to_string(board.border_bits) + "-bit border) found"
                              : "only " + std::to_string(out.tags) + " tags found (need " +
                                    std::to_string(options.min_tags) + ")");
  return out;
}

}  // namespace nbv::calib

namespace nbv::calib {

namespace {

// The first of `keys` present in `root` (Kalibr's camelCase, other tools' snake_case); an
// undefined node (false) when none is (YAML::Node() would be a defined null).
YAML::Node findKey(const YAML::Node& root, std::initializer_list<const char*> keys,
                   std::string* found) {
  for (const char* k : keys)
    if (root[k]) {
      *found = k;
      return root[k];
    }
  return root[*keys.begin()];
}

}  // namespace

std::optional<BoardSpec> readKalibrTarget(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<BoardSpec> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  // The one YAML reader (8 MiB, one document, bounded nesting and values), as for every file.
  if (!std::ifstream(path).good()) return fail("cannot read the file");
  std::string yaml_bad;
  const auto file = readYamlFile(path, &yaml_bad, "Kalibr target file");
  if (!file) {
    if (why)
      *why = yaml_bad.find(" map") != std::string::npos
                 ? path + ": not a Kalibr target file (" + yaml_bad + ")"
                 : yaml_bad;
    return std::nullopt;
  }
  const YAML::Node root = file->root;
  if (!root.IsMap()) return fail("not a Kalibr target file (no key: value map)");
  std::string key;
  const YAML::Node type = findKey(root, {"target_type", "targetType"}, &key);
  if (!type) return fail("no target_type (a Kalibr target file says target_type: 'aprilgrid')");
  const std::string type_name = type.IsScalar() ? type.Scalar() : "";
  if (type_name != "aprilgrid")
    return fail("target_type '" + type_name + "' is not 'aprilgrid' (only aprilgrids are read)");
  BoardSpec b;
  b.type = BoardType::KalibrGrid;
  b.family = "tag36h11";
  b.border_bits = 2;
  b.first_id = 0;
  double size = 0.0, spacing = 0.0;
  struct Field {
    std::initializer_list<const char*> keys;
    bool integer;
    int* i;
    double* d;
  };
  const Field fields[] = {{{"tagCols", "tag_cols"}, true, &b.cols, nullptr},
                          {{"tagRows", "tag_rows"}, true, &b.rows, nullptr},
                          {{"tagSize", "tag_size"}, false, nullptr, &size},
                          {{"tagSpacing", "tag_spacing"}, false, nullptr, &spacing}};
  for (const Field& f : fields) {
    const YAML::Node n = findKey(root, f.keys, &key);
    if (!n)
      return fail(std::string("no ") + *f.keys.begin() + " (or " + *(f.keys.begin() + 1) + ")");
    double v = 0.0;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      return fail(key + " must be a number, got '" + (n.IsScalar() ? n.Scalar() : "?") + "'");
    }
    if (!std::isfinite(v) || !(v > 0.0))
      return fail(key + " must be positive, got " + (n.IsScalar() ? n.Scalar() : "?"));
    if (f.integer) {
      if (v != std::floor(v) || v > 10000)
        return fail(key + " must be a whole number, got " + n.Scalar());
      *f.i = static_cast<int>(v);
    } else {
      *f.d = v;
    }
  }
  // The range of --tag-size: a tagSize of 30 (centimetres typed for metres) is refused here,
  // not found out from a rig of a 50 m baseline.
  if (size > kMaxKalibrTagSizeM)
    return fail("tagSize must be at most " + std::to_string(static_cast<int>(kMaxKalibrTagSizeM)) +
                " m (the range of --tag-size; Kalibr's tagSize is in metres), got " +
                std::to_string(size));
  b.tag_size_m = size;
  b.spacing_m = size * spacing;
  std::string bad;
  if (!b.isValid(&bad)) return fail(bad);
  return b;
}

}  // namespace nbv::calib
