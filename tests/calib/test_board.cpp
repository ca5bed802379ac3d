// Board geometry, rendering and detection against the rendered truth.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>

#include "calib_test_util.hpp"

namespace nbv::calib {
namespace {

using test::aprilGrid;
using test::kalibrGrid;
using test::TempDir;

TEST(BoardSpec, ChessboardPointsLieOnTheSquareGrid) {
  BoardSpec b;  // 9 x 6, 25 mm
  ASSERT_TRUE(b.isValid());
  ASSERT_EQ(b.pointCount(), 54);
  for (int i = 0; i < b.pointCount(); ++i) {
    const cv::Point3f p = b.point(i);
    EXPECT_FLOAT_EQ(p.x, static_cast<float>((i % 9) * 0.025));
    EXPECT_FLOAT_EQ(p.y, static_cast<float>((i / 9) * 0.025));
    EXPECT_FLOAT_EQ(p.z, 0.0f);
  }
}

TEST(BoardSpec, AprilGridCornersAreTheBlackSquaresCorners) {
  const BoardSpec b = aprilGrid();
  ASSERT_TRUE(b.isValid());
  ASSERT_EQ(b.pointCount(), 4 * 24);
  const double pitch = b.tag_size_m + b.spacing_m;
  for (int tag = 0; tag < 24; ++tag) {
    const double x0 = (tag % b.cols) * pitch, y0 = (tag / b.cols) * pitch;
    double sx = 0.0, sy = 0.0;
    for (int k = 0; k < 4; ++k) {
      const cv::Point3f p = b.point(4 * tag + k);
      EXPECT_TRUE(std::abs(p.x - x0) < 1e-6 || std::abs(p.x - x0 - b.tag_size_m) < 1e-6);
      EXPECT_TRUE(std::abs(p.y - y0) < 1e-6 || std::abs(p.y - y0 - b.tag_size_m) < 1e-6);
      sx += p.x;
      sy += p.y;
    }
    EXPECT_NEAR(sx / 4, x0 + 0.5 * b.tag_size_m, 1e-6);
    EXPECT_NEAR(sy / 4, y0 + 0.5 * b.tag_size_m, 1e-6);
  }
}

TEST(BoardSpec, InvalidSpecsNameTheValue) {
  std::string why;
  BoardSpec b;
  b.cols = 1;
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("cols 1"), std::string::npos) << why;
  b = BoardSpec{};
  b.square_m = -1.0;
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("square"), std::string::npos) << why;
  b = aprilGrid();
  b.spacing_m = 0.001;
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("spacing"), std::string::npos) << why;
  b = aprilGrid();
  b.first_id = 580;
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("tag36h11"), std::string::npos) << why;
  EXPECT_FALSE(parseBoardType("checkerboard").has_value());
  EXPECT_EQ(parseBoardType("apriltag"), BoardType::AprilGrid);
}

TEST(BoardFace, PrintedChessboardHasBlackTopLeftSquareAndWhiteMargin) {
  const BoardSpec b;
  const double ppm = 2000.0;  // 50 px per square
  const cv::Mat face = renderBoardFace(b, ppm);
  const cv::Rect2d a = b.printedArea();
  ASSERT_EQ(face.cols, static_cast<int>(std::ceil(a.width * ppm)));
  auto at = [&](double X, double Y) {
    return face.at<uint8_t>(static_cast<int>((Y - a.y) * ppm), static_cast<int>((X - a.x) * ppm));
  };
  EXPECT_EQ(at(-0.5 * b.square_m, -0.5 * b.square_m), 0);   // square (-1, -1): black
  EXPECT_EQ(at(0.5 * b.square_m, -0.5 * b.square_m), 255);  // its right neighbour: white
  EXPECT_EQ(at(0.5 * b.square_m, 0.5 * b.square_m), 0);
  EXPECT_EQ(at(-1.5 * b.square_m, 0.0), 255);  // margin
}

// Detected corners against the exact projection of the board points used to draw the image.
/// min_fraction: the share of the board's points that must be found in every view.
void expectDetectionMatchesTruth(const BoardSpec& board, double max_rms_px, double max_bias_px,
                                 double min_fraction = 1.0) {
  const StereoRig rig;
  const auto poses = sampleBoardPoses(rig, board, 4, 11);
  for (size_t i = 0; i < poses.size(); ++i)
    for (Eye eye : kEyes) {
      const cv::Mat img = renderBoardEye(rig, board, poses[i], eye);
      std::string why;
      auto det = detectBoard(img, board, {}, &why);
      ASSERT_TRUE(det) << "view " << i << ": " << why;
      if (min_fraction >= 1.0)
        ASSERT_EQ(det->ids.size(), static_cast<size_t>(board.pointCount()));
      else
        EXPECT_GE(det->ids.size(), min_fraction * board.pointCount()) << "view " << i;
      double sum2 = 0.0;
      cv::Point2d bias(0, 0);
      for (size_t k = 0; k < det->ids.size(); ++k) {
        cv::Point2d truth;
        ASSERT_TRUE(projectBoardPoint(rig, poses[i], eye, board.point(det->ids[k]), &truth));
        const cv::Point2d e = cv::Point2d(det->image_points[k]) - truth;
        sum2 += e.dot(e);
        bias += e;
      }
      const double n = static_cast<double>(det->ids.size());
      EXPECT_LT(std::sqrt(sum2 / n), max_rms_px) << "view " << i << " eye " << toString(eye);
      EXPECT_LT(std::abs(bias.x / n), max_bias_px) << "view " << i << " eye " << toString(eye);
      EXPECT_LT(std::abs(bias.y / n), max_bias_px) << "view " << i << " eye " << toString(eye);
    }
}

TEST(BoardDetection, ChessboardCornersMatchTheRenderedTruth) {
  expectDetectionMatchesTruth(BoardSpec{}, 0.15, 0.05);
}

TEST(BoardDetection, AprilGridCornersMatchTheRenderedTruthInTheirOrder) {
  // Wrong corner order or a missing half-pixel shift would show as errors of pixels.
  expectDetectionMatchesTruth(aprilGrid(), 0.4, 0.1);
}

// A board whose centre is near the right image edge: only part of it is inside the image, and
// the view still counts with the tags seen.
void expectPartialViewCounts(const BoardSpec& board) {
  const StereoRig rig;
  BoardPose pose;
  const cv::Rect2d a = board.printedArea();
  pose.p_BinRig = cv::Vec3d(0.23 - (a.x + 0.5 * a.width), -(a.y + 0.5 * a.height), 0.5);
  const cv::Mat img = renderBoardEye(rig, board, pose, Eye::Left);
  std::string why;
  auto det = detectBoard(img, board, {}, &why);
  ASSERT_TRUE(det) << why;
  EXPECT_GT(det->tags, 0);
  EXPECT_LT(det->tags, board.cols * board.rows);
  EXPECT_EQ(det->ids.size(), static_cast<size_t>(4 * det->tags));
}

TEST(BoardDetection, AprilGridPartialViewStillCounts) {
  expectPartialViewCounts(aprilGrid());
}

TEST(BoardDetection, KalibrGridCornersMatchTheRenderedTruthInTheirOrder) {
  // Steep views lose tags (one of these keeps 5 of 24); those found have their corners where
  // they belong, in Kalibr's order.
  expectDetectionMatchesTruth(kalibrGrid(), 0.2, 0.05, 0.2);
}

TEST(BoardDetection, KalibrGridPartialViewStillCounts) {
  expectPartialViewCounts(kalibrGrid());
}

// Kalibr's layout: tag 0 at the bottom-left, ids along a row then up; black squares at the gap
// crossings and around the grid; 2-bit tags (the black square 10 bits wide, no white ring).
TEST(BoardSpec, KalibrGridLayout) {
  const BoardSpec b = kalibrGrid();
  std::string why;
  ASSERT_TRUE(b.isValid(&why)) << why;
  const double pitch = b.tag_size_m + b.spacing_m, s = b.tag_size_m;
  // corner k = 3 is the tag's top-left; tag 0's is on the bottom row
  EXPECT_NEAR(b.point(4 * 0 + 3).y, (b.rows - 1) * pitch, 1e-6);
  EXPECT_NEAR(b.point(4 * 1 + 3).x, pitch, 1e-6);
  EXPECT_NEAR(b.point(4 * b.cols + 3).y, (b.rows - 2) * pitch, 1e-6);  // the next row is above
  EXPECT_NEAR(b.point(4 * 0 + 0).y, (b.rows - 1) * pitch + s, 1e-6);   // bottom-left corner
  const double ppm = 8000.0;  // 32 px per tag, 3.2 px per bit
  const cv::Mat face = renderBoardFace(b, ppm);
  const cv::Rect2d a = b.printedArea();
  auto at = [&](double X, double Y) {
    return face.at<uint8_t>(static_cast<int>((Y - a.y) * ppm), static_cast<int>((X - a.x) * ppm));
  };
  const double bit = s / 10;
  EXPECT_EQ(at(-0.5 * b.spacing_m, -0.5 * b.spacing_m), 0);  // the outer corner square
  EXPECT_EQ(at(pitch - 0.5 * b.spacing_m, pitch - 0.5 * b.spacing_m), 0);  // a crossing
  EXPECT_EQ(at(0.5 * s, -0.5 * b.spacing_m), 255);         // the gap above tag row 0
  EXPECT_EQ(at(pitch - 0.5 * b.spacing_m, 0.5 * s), 255);  // the gap between two tags
  EXPECT_EQ(at(1.5 * bit, 0.5 * s), 0);                    // the 2-bit border's inner bit
  EXPECT_EQ(at(-1.5 * b.spacing_m, 0.5 * s), 255);         // the margin
  EXPECT_NE(b.describe().find("Kalibr"), std::string::npos);
  EXPECT_NE(b.describe().find("2-bit"), std::string::npos);
  EXPECT_EQ(parseBoardType("aprilgrid"), BoardType::KalibrGrid);
  EXPECT_STREQ(boardTypeName(BoardType::KalibrGrid), "aprilgrid");
}

TEST(BoardSpec, KalibrGridNeedsAGapOfOneBitAndKnownIds) {
  BoardSpec b = kalibrGrid();
  b.spacing_m = 0.5 * b.tag_size_m / 10;
  std::string why;
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("tag size / 10"), std::string::npos) << why;
  b = kalibrGrid();
  b.family = "tagStandard41h12";
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("tagStandard41h12"), std::string::npos) << why;
  b = kalibrGrid();
  b.first_id = 580;
  EXPECT_FALSE(b.isValid(&why));
  EXPECT_NE(why.find("587"), std::string::npos) << why;
}

std::string writeTarget(const TempDir& dir, const std::string& text) {
  const std::string path = dir / "target.yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(KalibrTarget, ReadsBothSpellings) {
  TempDir dir("target");
  for (const std::string text :
       {"target_type: 'aprilgrid'\ntagCols: 6\ntagRows: 5\ntagSize: 0.088\ntagSpacing: 0.3\n",
        "target_type: aprilgrid  # Target type\ntag_rows: 5\ntag_cols: 6\ntag_size: 0.088\n"
        "tag_spacing: 0.3          # Ratio of space between tags to tagSize\n"}) {
    std::string why;
    const auto b = readKalibrTarget(writeTarget(dir, text), &why);
    ASSERT_TRUE(b) << why << "\n" << text;
    EXPECT_EQ(b->type, BoardType::KalibrGrid);
    EXPECT_EQ(b->cols, 6);
    EXPECT_EQ(b->rows, 5);
    EXPECT_DOUBLE_EQ(b->tag_size_m, 0.088);
    EXPECT_NEAR(b->spacing_m, 0.0264, 1e-12);
    EXPECT_NEAR(b->tag_size_m + b->spacing_m, 0.1144, 1e-12);  // the pitch
    EXPECT_EQ(b->family, "tag36h11");
    EXPECT_EQ(b->border_bits, 2);
  }
}

TEST(KalibrTarget, BadFilesNameTheFileAndKey) {
  TempDir dir("target_bad");
  const std::string ok = "tagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n";
  const std::pair<std::string, std::string> cases[] = {
      {"target_type: 'checkerboard'\ntargetCols: 6\n", "checkerboard"},
      {ok, "target_type"},
      {"target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\n", "tagSpacing"},
      {"target_type: aprilgrid\ntagCols: 6.5\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.3\n",
       "tagCols"},
      {"target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: -1\ntagSpacing: 0.3\n", "tagSize"},
      {"target_type: aprilgrid\ntagCols: 6\ntagRows: six\ntagSize: 0.088\ntagSpacing: 0.3\n",
       "tagRows"},
      {"target_type: aprilgrid\ntagCols: 6\ntagRows: 6\ntagSize: 0.088\ntagSpacing: 0.01\n",
       "spacing"},
      {"target_type: [aprilgrid\n", "YAML"},
      {"- a\n- b\n", "not a Kalibr target"}};
  for (const auto& [text, what] : cases) {
    std::string why;
    const std::string path = writeTarget(dir, text);
    EXPECT_FALSE(readKalibrTarget(path, &why)) << text;
    EXPECT_NE(why.find(what), std::string::npos) << why;
    EXPECT_NE(why.find(path), std::string::npos) << why;
    EXPECT_FALSE(readKalibrTarget(path, nullptr));  // why may be null
  }
  std::string why;
  EXPECT_FALSE(readKalibrTarget(dir / "missing.yaml", &why));
  EXPECT_NE(why.find("missing.yaml"), std::string::npos) << why;
}

TEST(BoardDetection, BlankImageIsNotABoard) {
  const cv::Mat blank(480, 640, CV_8UC1, cv::Scalar(128));
  std::string why;
  EXPECT_FALSE(detectBoard(blank, BoardSpec{}, {}, &why));
  EXPECT_NE(why.find("chessboard"), std::string::npos) << why;
  EXPECT_FALSE(detectBoard(blank, aprilGrid(), {}, &why));
  EXPECT_NE(why.find("tag"), std::string::npos) << why;
}

TEST(BoardRender, DistortionMovesPointsRadiallyAsModelled) {
  // With k1 > 0 an off-centre corner is imaged farther from the principal point by 1 + k1 r^2.
  const StereoRig rig;
  const BoardSpec board;
  const auto pose = sampleBoardPoses(rig, board, 1, 5).front();
  RenderOptions ro;
  ro.k1 = 0.05;
  const cv::Mat img = renderBoardEye(rig, board, pose, Eye::Left, ro);
  auto det = detectBoard(img, board);
  ASSERT_TRUE(det);
  const cv::Matx33d K = cameraMatrixCv(rig);
  double sum2 = 0.0;
  for (size_t k = 0; k < det->ids.size(); ++k) {
    cv::Point2d ideal;
    ASSERT_TRUE(projectBoardPoint(rig, pose, Eye::Left, board.point(det->ids[k]), &ideal));
    const double x = (ideal.x - K(0, 2)) / K(0, 0), y = (ideal.y - K(1, 2)) / K(1, 1);
    const double g = 1.0 + ro.k1 * (x * x + y * y);
    const cv::Point2d expected(K(0, 0) * x * g + K(0, 2), K(1, 1) * y * g + K(1, 2));
    const cv::Point2d e = cv::Point2d(det->image_points[k]) - expected;
    sum2 += e.dot(e);
  }
  EXPECT_LT(std::sqrt(sum2 / static_cast<double>(det->ids.size())), 0.2);
}

}  // namespace
}  // namespace nbv::calib
