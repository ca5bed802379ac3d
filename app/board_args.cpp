#include "board_args.hpp"

namespace nbv::app {

void BoardArgs::add(CLI::App* sub) {
  sub->add_option("--board", board, "board type: chessboard or apriltag (tag36h11 grid)")
      ->capture_default_str();
  sub->add_option("--cols", cols, "inner corners (chessboard) or tags per row")
      ->capture_default_str();
  sub->add_option("--rows", rows, "inner corners (chessboard) or tags per column")
      ->capture_default_str();
  sub->add_option("--square", square, "chessboard square size (its unit is b's), metres")
      ->capture_default_str();
  sub->add_option("--tag-size", tag_size, "AprilTag black-square edge, metres")
      ->capture_default_str();
  sub->add_option("--tag-spacing", tag_spacing, "gap between neighbouring tags, metres")
      ->capture_default_str();
  sub->add_option("--first-id", first_id, "id of the grid's top-left tag")->capture_default_str();
}

std::optional<calib::BoardSpec> BoardArgs::spec(std::string* why) const {
  const auto type = calib::parseBoardType(board);
  if (!type) {
    *why = "unknown board '" + board + "' (expected chessboard or apriltag)";
    return std::nullopt;
  }
  calib::BoardSpec b;
  b.type = *type;
  b.cols = cols;
  b.rows = rows;
  b.square_m = square;
  b.tag_size_m = tag_size;
  b.spacing_m = tag_spacing;
  b.first_id = first_id;
  std::string bad;
  if (!b.isValid(&bad)) {
    *why = "board: " + bad;
    return std::nullopt;
  }
  return b;
}

}  // namespace nbv::app
