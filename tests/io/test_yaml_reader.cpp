// The one YAML reader (io/yaml_reader): OpenCV's dialect in front of yaml-cpp, the limits, and
// every kind of file nbv writes read back through it.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <opencv2/core.hpp>

#include "io_test_util.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/io/yaml_reader.hpp"
#include "nbv_test/data.hpp"
#include "rig_fixtures.hpp"

namespace nbv {
namespace {
using test::readText;
using test::TempDir;
using test::writeText;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string replaceAll(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

// parseYaml's message for `text` ("" when it reads), checked to end within 2 s.
std::string refusal(const std::string& text) {
  const auto t0 = std::chrono::steady_clock::now();
  std::string why;
  const bool ok = parseYaml(text, "f.yaml", &why).has_value();
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 2.0);
  return ok ? "" : why;
}

TEST(YamlNormalization, OpenCvDialectBecomesYamlLineForLine) {
  EXPECT_EQ(normalizeOpenCvYaml("%YAML:1.0\n---\na: 1\n"), "\n---\na: 1\n");
  EXPECT_EQ(normalizeOpenCvYaml("\xEF\xBB\xBF%YAML:1.0\na: 1\n"), "\xEF\xBB\xBF\na: 1\n");
  EXPECT_EQ(normalizeOpenCvYaml("   data:[1, 2,\n 3]\nb:{c: 1}\n"),
            "   data: [1, 2,\n 3]\nb: {c: 1}\n");
  // ORB-SLAM2's "Viewer.PointSize:2" and FileStorage's inline maps, also over two lines.
  EXPECT_EQ(normalizeOpenCvYaml("Viewer.PointSize:2\n  - k:-1\n"),
            "Viewer.PointSize: 2\n  - k: -1\n");
  EXPECT_EQ(normalizeOpenCvYaml("- { id:0, x:-6.4e-01,\n    y:2. }\n"),
            "- { id: 0, x: -6.4e-01,\n    y: 2. }\n");
  // Untouched: YAML already, quoted text, comments, a ':' inside a value.
  for (const char* same : {"a: [1, 2]\n", "s: \"k:[1]\"\n", "s: 'k:{1}'\n", "a: 1 # k:[1]\n",
                           "u: {w: http://x:80}\n", "t: 12:30\n", "- {id: 1}\n"})
    EXPECT_EQ(normalizeOpenCvYaml(same), same);
}

TEST(YamlReader, OrbSlam2ShapeWithDataWithoutASpaceReadsAsWithTheSpace) {
  // ORB-SLAM2's Examples/Stereo/EuRoC.yaml writes some matrices as "data:[...]" and a key as
  // "Viewer.PointSize:2" (FileStorage reads both, plain YAML does not): the same settings with and
  // without the spaces give one rig.
  TempDir dir;
  const std::string spaced = test::orbSlam2Settings(test::eurocCv());
  const std::string tight =
      replaceAll(spaced, "data: ", "data:") + "Viewer.PointSize:2\nViewer.ViewpointF: 500\n";
  ASSERT_NE(tight, spaced);
  test::write(dir / "spaced.yaml", spaced);
  test::write(dir / "tight.yaml", tight);
  std::string why;
  const auto a = readRig(dir / "spaced.yaml", {}, nullptr, &why);
  ASSERT_TRUE(a) << why;
  const auto b = readRig(dir / "tight.yaml", {}, nullptr, &why);
  ASSERT_TRUE(b) << why;
  EXPECT_EQ(a->rig.focal_px, b->rig.focal_px);
  EXPECT_EQ(a->rig.baseline_m, b->rig.baseline_m);
  EXPECT_EQ(cv::norm(a->model->K2, b->model->K2, cv::NORM_INF), 0.0);
}

TEST(YamlReader, MatricesKeepTheirTypeAndChannels) {
  std::string why;
  const auto y = parseYaml(
      "%YAML:1.0\n---\nA: !!opencv-matrix\n   rows: 2\n   cols: 1\n   dt: f\n   data: [ 1.5, 2 ]\n"
      "B: !!opencv-matrix\n   rows: 1\n   cols: 2\n   dt: \"3d\"\n   data: [ 1, 2, 3, 4, 5, 6 ]\n"
      "C: {rows: 1, cols: 2, data: [7, 8]}\n",
      "m.yaml", &why);
  ASSERT_TRUE(y) << why;
  cv::Mat a, b, c;
  ASSERT_TRUE(yamlMatrix(y->root["A"], &a));
  EXPECT_EQ(a.type(), CV_32FC1);
  EXPECT_EQ(a.rows, 2);
  EXPECT_EQ(a.at<float>(1, 0), 2.0f);
  ASSERT_TRUE(yamlMatrix(y->root["B"], &b));
  EXPECT_EQ(b.type(), CV_64FC3);
  EXPECT_EQ(b.cols, 2);
  EXPECT_EQ(b.at<cv::Vec3d>(0, 1)[2], 6.0);
  ASSERT_TRUE(yamlMatrix(y->root["C"], &c));  // ROS / EuRoC: no dt, doubles
  EXPECT_EQ(c.type(), CV_64FC1);
  EXPECT_EQ(c.at<double>(0, 1), 8.0);
  EXPECT_FALSE(yamlMatrix(y->root["missing"], &c));
}

TEST(YamlReader, RefusalsNameFileAndLine) {
  EXPECT_EQ(refusal("a: 1\nb:\n  c: 1\n  c: 2\n"), "f.yaml:4: key 'c' appears twice");
  EXPECT_EQ(refusal("a:\n  b: 1\n  :\n"), "f.yaml:3: expected 'key: value', got an empty key");
  EXPECT_EQ(refusal("a: 1\n---\nb: 2\n"),
            "f.yaml:2: a second YAML document ('---'); nbv reads files with one document");
  EXPECT_EQ(refusal("- 1\n- 2\n"), "f.yaml:1: not a YAML map (the document must be a map of keys)");
  EXPECT_EQ(refusal("a: 1\n[x]: 2\n"), "f.yaml:2: a key must be a name, not a list or map");
  EXPECT_EQ(refusal("a: [1, 2\n"),
            "f.yaml: corrupt YAML: line 2, column 1: end of sequence flow not found");
  EXPECT_EQ(refusal("a: 1\n\tb: 2\n"),
            "f.yaml: corrupt YAML: line 2, column 1: illegal tab when looking for indentation");
  EXPECT_EQ(refusal("# only a comment\n"), "f.yaml: empty YAML file");
  EXPECT_EQ(refusal("a: " + std::string(kMaxYamlScalar + 1, 'x') + "\n"),
            "f.yaml:1: value longer than 1024 characters");
  EXPECT_EQ(refusal("m: !!opencv-matrix\n  rows: 2\n  cols: 2\n  dt: d\n  data: [1, 2, 3]\n"),
            "f.yaml:2: matrix data holds 3 values, rows x cols x channels is 4");
  EXPECT_EQ(refusal("m: !!opencv-matrix\n  rows: 1\n  cols: 1\n  data: [1]\n"),
            "f.yaml:2: a matrix needs rows, cols, dt and data");
  EXPECT_EQ(refusal("m: {rows: 1, cols: 1, dt: x, data: [1]}\n"),
            "f.yaml:1: matrix dt must be one of u c w s i f d (with 1-4 channels)");
  EXPECT_EQ(refusal("m: {rows: 1, cols: 1, data: [a]}\n"),
            "f.yaml:1: matrix data must be a list of numbers");
  EXPECT_EQ(refusal("m: {rows: 1e9, cols: 1, data: [1]}\n"),
            "f.yaml:1: matrix rows must be an integer in 0..100000");
  EXPECT_EQ(refusal(std::string("a: 1\n\0", 6)), "f.yaml: binary file, not YAML");
}

// yaml-cpp on its own recurses once per level (up to about 1000 levels, then "bad file"), and
// shares aliased nodes, so a walk of an alias bomb is exponential and one of "&a [*a]" endless:
// the event pass refuses all of them before a tree is built.
TEST(YamlReader, DeepNestingAliasBombsAndTooManyValuesAreRefusedFast) {
  const int deep = kMaxYamlDepth + 1;
  EXPECT_TRUE(contains(refusal("a: " + std::string(deep, '[') + std::string(deep, ']') + "\n"),
                       "f.yaml:1: nested too deeply"));
  std::string dashes = "a:\n";
  for (int i = 0; i < deep; ++i) dashes += "- ";
  EXPECT_TRUE(contains(refusal(dashes + "x\n"), "f.yaml:2: nested too deeply"));
  std::string block;
  for (int i = 0; i < deep; ++i) block += std::string(i, ' ') + "k:\n";
  EXPECT_TRUE(contains(refusal(block + std::string(deep, ' ') + "v\n"), "nested too deeply"));
  // Billion laughs: 10 levels of 10 aliases each stand for 10^10 values.
  std::string laughs = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    const std::string prev = "*a" + std::to_string(i - 1);
    laughs += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int j = 0; j < 10; ++j) laughs += (j ? ", " : "") + prev;
    laughs += "]\n";
  }
  EXPECT_TRUE(contains(refusal(laughs), "values (aliases counted as what they stand for)"));
  EXPECT_EQ(refusal("a: &a [1, *a]\n"), "f.yaml:1: an alias to the node that holds it");
  // A few aliases are fine.
  EXPECT_EQ(refusal("a: &a [1, 2]\nb: *a\n"), "");
  std::string items = "a: [";
  for (std::size_t i = 0; i <= kMaxYamlValues; ++i) items += "1,";
  EXPECT_TRUE(contains(refusal(items + "1]\n"), "more than 262144 values"));
}

TEST(YamlReader, NumbersAndStringsAsFileStorageTellsThemApart) {
  std::string why;
  const auto y = parseYaml("i: 12\nr: -1.5e-3\nd: 1.\ns: abc\nq: \"12\"\ninf: .inf\nhex: 0x10\n",
                           "n.yaml", &why);
  ASSERT_TRUE(y) << why;
  double v = 0;
  EXPECT_TRUE(yamlNumber(y->root["i"], &v));
  EXPECT_EQ(v, 12.0);
  EXPECT_TRUE(yamlNumber(y->root["r"], &v));
  EXPECT_EQ(v, -1.5e-3);
  EXPECT_TRUE(yamlNumber(y->root["d"], &v));  // FileStorage writes reals as "1."
  EXPECT_EQ(v, 1.0);
  EXPECT_TRUE(yamlNumber(y->root["inf"], &v));
  EXPECT_TRUE(std::isinf(v));
  EXPECT_FALSE(yamlNumber(y->root["s"], &v));
  EXPECT_FALSE(yamlNumber(y->root["q"], &v));  // quoted: a string
  EXPECT_FALSE(yamlNumber(y->root["hex"], &v));
  EXPECT_FALSE(yamlNumber(y->root["missing"], &v));
  EXPECT_TRUE(yamlIsString(y->root["s"]));
  EXPECT_TRUE(yamlIsString(y->root["q"]));
  EXPECT_FALSE(yamlIsString(y->root["i"]));
  EXPECT_FALSE(yamlChild(y->root["i"], "x").IsDefined());  // no throw on a scalar
}

TEST(YamlReader, WhatFileStorageWritesReadsBack) {
  cv::FileStorage fs(
      ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << 1.25, 0, 3, 0, 1e-300, 4, 0, 0, 1);
  fs << "n" << 7 << "x" << 0.1 << "name"
     << "a b: c"
     << "K" << K << "list"
     << "[" << 1 << 2.5 << "]"
     << "tags"
     << "[";
  for (int i = 0; i < 3; ++i)
    fs << "{:"
       << "id" << i << "x" << -0.5 * i << "}";
  fs << "]";
  const std::string text = fs.releaseAndGetString();
  std::string why;
  const auto y = parseYaml(text, "w.yaml", &why);
  ASSERT_TRUE(y) << why << "\n" << text;
  double v = 0;
  EXPECT_TRUE(yamlNumber(y->root["n"], &v));
  EXPECT_EQ(v, 7.0);
  EXPECT_TRUE(yamlNumber(y->root["x"], &v));
  EXPECT_EQ(v, 0.1);
  std::string s;
  EXPECT_TRUE(yamlText(y->root["name"], &s));
  EXPECT_EQ(s, "a b: c");
  cv::Mat back;
  ASSERT_TRUE(yamlMatrix(y->root["K"], &back));
  EXPECT_EQ(cv::norm(back, K, cv::NORM_INF), 0.0);
  EXPECT_EQ(y->root["list"].size(), 2u);
  ASSERT_EQ(y->root["tags"].size(), 3u);
  EXPECT_TRUE(yamlNumber(y->root["tags"][2]["x"], &v));
  EXPECT_EQ(v, -1.0);
}

TEST(YamlReader, ScenesNbvWritesAndShippedScenesReadBack) {
  std::string why;
  const auto scene = loadScene(test::defaultScenePath(), &why);
  ASSERT_TRUE(scene) << why;
  TempDir dir;
  ASSERT_TRUE(saveScene(dir / "s.yaml", *scene, &why)) << why;
  const auto back = loadScene(dir / "s.yaml", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->tags.size(), scene->tags.size());
  for (std::size_t i = 0; i < scene->tags.size(); ++i) {
    EXPECT_EQ(back->tags[i].id, scene->tags[i].id);
    EXPECT_EQ(back->tags[i].position.x(), scene->tags[i].position.x());
    EXPECT_EQ(back->tags[i].yaw, scene->tags[i].yaw);
  }
  EXPECT_EQ(back->rig.focal_px, scene->rig.focal_px);
  EXPECT_EQ(back->start.theta, scene->start.theta);
  // A rig file as saveRigFile wrote it before the one reader (a fuzzing seed) still reads.
  const auto rf = loadRigFile(
      std::string(NBV_DATA_DIR) + "/../tests/fuzz/corpus/rig/seed_rig_with_model.yaml", &why);
  ASSERT_TRUE(rf) << why;
  EXPECT_EQ(rf->rig.image_width, 640);
  ASSERT_TRUE(rf->model);
  EXPECT_EQ(rf->model->K1.at<double>(0, 0), 530.0);
}

}  // namespace
}  // namespace nbv
