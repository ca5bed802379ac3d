// The board options shared by `nbv calibrate` and `nbv render-board`.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "commands.hpp"
#include "nbv/calib/board.hpp"

namespace nbv::app {

struct BoardArgs {
  /// Set by spec() when what failed is a file (--target): exit class 1, not a usage error.
  mutable bool file_error = false;
  std::string board = "chessboard";
  int cols = 9, rows = 6;
  double square = 0.025, tag_size = 0.04, tag_spacing = 0.012;
  int first_id = 0;
  std::string target;  ///< --target: Kalibr's target.yaml (with --board aprilgrid)
  TagArgs tags;        ///< --family, --border-bits of the AprilTag grids
  void add(CLI::App* sub);
  /// The board these options describe; std::nullopt with *why naming the option at fault.
  std::optional<calib::BoardSpec> spec(std::string* why) const;
};

}  // namespace nbv::app
