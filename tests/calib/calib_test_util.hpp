// Shared helpers of the calib tests: rendered board sets of a known rig, temporary folders.
#pragma once

#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "nbv/calib/board_render.hpp"
#include "nbv/calib/stereo_calibration.hpp"
#include "nbv_test/temp_dir.hpp"

namespace nbv::calib::test {

using nbv::test::TempDir;

inline BoardSpec aprilGrid() {
  BoardSpec b;
  b.type = BoardType::AprilGrid;
  b.cols = 6;
  b.rows = 4;
  b.tag_size_m = 0.04;
  b.spacing_m = 0.012;
  return b;
}

/// Kalibr's aprilgrid: 6 x 4 tag36h11 with a 2-bit border, 4 cm tags, spacing ratio 0.3.
inline BoardSpec kalibrGrid() {
  BoardSpec b;
  b.type = BoardType::KalibrGrid;
  b.cols = 6;
  b.rows = 4;
  b.tag_size_m = 0.04;
  b.spacing_m = 0.3 * 0.04;
  b.border_bits = 2;
  return b;
}

/// `count` rendered stereo pairs of `board` seen by `rig` (deterministic for `seed`).
inline std::vector<StereoImages> renderSet(const StereoRig& rig, const BoardSpec& board, int count,
                                           unsigned seed, const RenderOptions& render = {},
                                           double min_visible = 1.0) {
  PoseSamplerOptions sampler;
  sampler.min_visible = min_visible;
  const auto poses = sampleBoardPoses(rig, board, count, seed, sampler);
  std::vector<StereoImages> views;
  for (size_t i = 0; i < poses.size(); ++i) {
    StereoImages v;
    v.left_name = "left_" + std::to_string(i);
    v.right_name = "right_" + std::to_string(i);
    v.left = renderBoardEye(rig, board, poses[i], Eye::Left, render);
    v.right = renderBoardEye(rig, board, poses[i], Eye::Right, render);
    views.push_back(std::move(v));
  }
  return views;
}

}  // namespace nbv::calib::test
