// Calibration boards: a chessboard (inner corners), nbv's AprilTag grid (tag36h11) and Kalibr's
// aprilgrid, their geometry in the board frame, their printable image, and their detection in a
// camera image; Kalibr's target.yaml.
#pragma once

#include <functional>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace nbv::calib {

enum class BoardType { Chessboard, AprilGrid, KalibrGrid };

/// Parses "chessboard", "apriltag" (nbv's grid) or "aprilgrid" (Kalibr's); std::nullopt for
/// anything else.
std::optional<BoardType> parseBoardType(const std::string& name);
const char* boardTypeName(BoardType type);

/// A planar board. Board frame: X to the right along a row, Y down along a column, Z = X x Y
/// (into the board, away from a camera that sees its printed face); the plane is Z = 0; metres.
///
/// Chessboard: cols x rows INNER corners; corner (c, r) is at (c * square_m, r * square_m, 0);
/// the printed board has (cols + 1) x (rows + 1) squares, the top-left one black.
///
/// AprilTag grid: cols x rows tags of family tag36h11, ids first_id + r * cols + c row-major.
/// tag_size_m is the AprilTag library's tag size: the edge of the black square (the 8 x 8 bit
/// region inside the 1-bit white border). spacing_m is the white gap between the black squares
/// of neighbouring tags. The black square of tag (c, r) has its top-left corner at
/// (c * pitch, r * pitch, 0), pitch = tag_size_m + spacing_m.
///
/// Kalibr aprilgrid: cols x rows tags of `family` (tag36h11) with a `border_bits` (2) black
/// border and no white ring of their own; tag id first_id + k at column k mod cols and row
/// k div cols counted from the BOTTOM, as Kalibr prints it (tag 0 bottom-left): its black square
/// has its top-left corner at (c * pitch, (rows - 1 - r) * pitch, 0), pitch = tag_size_m +
/// spacing_m (Kalibr: tagSize (1 + tagSpacing)). Black squares spacing_m wide fill the crossings
/// of the white gaps, and the corners around the grid, touching the tags' corners.
struct BoardSpec {
  BoardType type = BoardType::Chessboard;
  int cols = 9;                     ///< inner corners (chessboard) or tags (AprilTag grid) per row
  int rows = 6;                     ///< inner corners or tags per column
  double square_m = 0.025;          ///< chessboard square edge, metres
  double tag_size_m = 0.04;         ///< AprilTag black-square edge, metres
  double spacing_m = 0.012;         ///< AprilTag gap between black squares, metres (>= one bit)
  int first_id = 0;                 ///< id of the first tag (top-left; Kalibr: bottom-left)
  std::string family = "tag36h11";  ///< AprilTag grids: the tags' family
  int border_bits = 1;              ///< AprilTag grids: their black border (Kalibr: 2)

  /// True when usable; otherwise *why names the offending value.
  bool isValid(std::string* why = nullptr) const;
  /// Number of board points: cols * rows corners, or 4 per tag.
  int pointCount() const;
  /// Board-frame position of point `index` (chessboard: r * cols + c; AprilTag grid:
  /// 4 * (tag index) + k, k = 0..3 the corner in the AprilTag library's detection order).
  cv::Point3f point(int index) const;
  /// e.g. "chessboard 9x6 inner corners, square 0.025 m".
  std::string describe() const;
  /// Extent of the printed area in the board frame (including a white margin): min and max X, Y.
  cv::Rect2d printedArea() const;
};

/// Maps a board-frame point (X, Y, 0) to an image position in OpenCV's pixel convention (pixel
/// centres at integer coordinates); returns false when the point is behind the camera.
using BoardToImage = std::function<bool(const cv::Point2d& board_xy, cv::Point2d* px)>;

/// Draws the board's printed face (white area, black squares or tags) into an 8-bit gray image
/// through `to_image`, as exact sub-pixel polygons (no anti-aliasing: supersample and average for
/// that). Polygons with a vertex behind the camera are skipped.
void drawBoard(cv::Mat& image, const BoardSpec& board, const BoardToImage& to_image);

/// The printable board face: 8-bit gray, `px_per_m` pixels per metre, 4x supersampled. Board
/// point (X, Y) lands at continuous column (X - area.x) * px_per_m (pixel i covers [i, i+1)).
cv::Mat renderBoardFace(const BoardSpec& board, double px_per_m);

/// Board points found in one image. image_points use OpenCV's pixel convention (pixel centres at
/// integer coordinates), as calib3d expects. ids[i] is the board point index of image_points[i].
struct BoardDetection {
  std::vector<int> ids;
  std::vector<cv::Point2f> image_points;
  int tags = 0;  ///< AprilTag grid: tags decoded (chessboard: 0)
};

struct DetectOptions {
  /// Chessboard: also try at 2x scale when not found at 1x (as OpenCV's stereo_calib does).
  bool try_upscale = true;
  /// Chessboard: half size of the cornerSubPix window (pixels).
  int subpix_half_window = 11;
  /// AprilTag: image decimation before quad detection (1 = full resolution).
  float quad_decimate = 1.0f;
  /// AprilTag: minimum tags in a view for it to count.
  int min_tags = 1;
};

/// Reads Kalibr's target file (plain YAML): target_type 'aprilgrid' with tagCols, tagRows,
/// tagSize (the black square's edge, metres) and tagSpacing (the gap over tagSize), or their
/// snake_case spellings tag_cols, tag_rows, tag_size, tag_spacing. The board is a KalibrGrid of
/// tag36h11 with a 2-bit border, spacing_m = tagSize * tagSpacing. std::nullopt with *why naming
/// the file and key otherwise (another target_type, a missing or bad value).
/// The file is read by the one YAML reader (readYamlFile: 8 MiB, one document, ...), and tagSize
/// must lie in (0, kMaxKalibrTagSizeM], the range of --tag-size.
std::optional<BoardSpec> readKalibrTarget(const std::string& path, std::string* why);
/// Largest tagSize of a Kalibr target file, metres (the range of calibrate's --tag-size).
constexpr double kMaxKalibrTagSizeM = 10.0;

/// Finds the board in an 8-bit gray (or BGR) image. std::nullopt with *why when it is not found
/// (a chessboard must be seen whole; an AprilTag grid counts with any min_tags tags of its ids).
std::optional<BoardDetection> detectBoard(const cv::Mat& image, const BoardSpec& board,
                                          const DetectOptions& options = {},
                                          std::string* why = nullptr);

}  // namespace nbv::calib
