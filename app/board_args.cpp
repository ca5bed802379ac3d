#include "board_args.hpp"

namespace nbv::app {

void BoardArgs::add(CLI::App* sub) {
  sub->add_option("--board", board,
                  "board type: chessboard, apriltag (nbv's tag36h11 grid, white gaps) or "
                  "aprilgrid (Kalibr's: 2-bit tags, black squares at their corners, tag 0 "
                  "bottom-left; partial views count)")
      ->capture_default_str();
  sub->add_option("--target", target,
                  "Kalibr target.yaml of the aprilgrid (target_type aprilgrid, tagCols, tagRows, "
                  "tagSize, tagSpacing or their snake_case spellings); replaces --cols, --rows, "
                  "--tag-size and --tag-spacing");
  sub->add_option("--cols", cols, "inner corners (chessboard) or tags per row")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxBoardSide));
  sub->add_option("--rows", rows, "inner corners (chessboard) or tags per column")
      ->capture_default_str()
      ->check(inIntRange(1, kMaxBoardSide));
  sub->add_option("--square", square, "chessboard square size (its unit is b's), metres")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxBoardLengthM, true));
  sub->add_option("--tag-size", tag_size, "AprilTag black-square edge, metres")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxBoardLengthM, true));
  sub->add_option("--tag-spacing", tag_spacing, "gap between neighbouring tags, metres")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxBoardLengthM));
  sub->add_option("--first-id", first_id, "id of the grid's first tag")
      ->capture_default_str()
      ->check(inIntRange(0, kMaxTagId));
  tags.add(sub, " (default: tag36h11, border 1 for apriltag and 2 for aprilgrid)");
}

std::optional<calib::BoardSpec> BoardArgs::spec(std::string* why) const {
  const auto type = calib::parseBoardType(board);
  if (!type) {
    *why = "--board: unknown board '" + board + "' (expected chessboard, apriltag or aprilgrid)";
    return std::nullopt;
  }
  calib::BoardSpec b;
  if (!target.empty()) {
    if (*type != calib::BoardType::KalibrGrid) {
      *why = "--target " + target + ": a Kalibr target file needs --board aprilgrid";
      return std::nullopt;
    }
    const auto t = calib::readKalibrTarget(target, why);
    if (!t) {
      file_error = true;
      *why = "--target " + *why;
      return std::nullopt;
    }
    b = *t;
  } else {
    b.type = *type;
    b.cols = cols;
    b.rows = rows;
    b.square_m = square;
    b.tag_size_m = tag_size;
    b.spacing_m = tag_spacing;
    b.border_bits = *type == calib::BoardType::KalibrGrid ? 2 : 1;
  }
  b.first_id = first_id;
  if (*type != calib::BoardType::Chessboard && !tags.resolve(&b.family, &b.border_bits, why))
    return std::nullopt;
  std::string bad;
  if (!b.isValid(&bad)) {
    *why = "board: " + bad;
    return std::nullopt;
  }
  return b;
}

}  // namespace nbv::app
