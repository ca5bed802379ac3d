// Issue 32, guards in the readers: the one image reader (format from the first bytes, the size
// its header declares checked before decoding, whatever the file is called) and the scene
// reader's family, id range and tag count.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "io_test_util.hpp"
#include "nbv/io/image_file.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv_test/data.hpp"
#include "nbv_test/png_header.hpp"

namespace nbv {
namespace {
namespace fs = std::filesystem;
using test::readText;
using test::TempDir;
using test::writeText;

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

std::string le32(std::uint32_t v) {
  std::string s(4, '\0');
  for (int i = 0; i < 4; ++i)
    s[static_cast<std::size_t>(i)] = static_cast<char>((v >> (8 * i)) & 0xFF);
  return s;
}

TEST(ImageReader, OversizedHeadersAreRefusedWhateverTheNameAndFormat) {
  TempDir dir("image-reader");
  // PNG, JPEG (SOF0), BMP and TIFF headers declaring 16384 x 16384, none named for its format.
  std::string jpeg("\xFF\xD8\xFF\xE0\x00\x04\x00\x00\xFF\xC0\x00\x11\x08\x40\x00\x40\x00\x03", 18);
  jpeg += std::string(16, '\0');
  std::string bmp = "BM" + std::string(16, '\0') + le32(16384) + le32(16384) + std::string(8, '\0');
  std::string tiff("II*\0\x08\0\0\0", 8);
  tiff += std::string("\x02\0", 2);
  tiff += std::string("\0\x01\x04\0\x01\0\0\0", 8) + le32(16384);
  tiff += std::string("\x01\x01\x04\0\x01\0\0\0", 8) + le32(16384);
  const std::vector<std::pair<std::string, std::string>> files{
      {"bomb.tif", test::pngHeaderBytes(16384, 16384, 8, 0)},
      {"bomb.png", jpeg},
      {"bomb", bmp},
      {"bomb.jpg", tiff}};
  for (const auto& [name, bytes] : files) {
    writeText(dir / name, bytes);
    std::string why;
    EXPECT_FALSE(readImageHeader(dir / name, &why)) << name;
    EXPECT_TRUE(contains(why, name + ": ")) << why;
    EXPECT_TRUE(contains(why, "16384x16384 px")) << why;
    EXPECT_FALSE(readImage(dir / name, &why, cv::IMREAD_GRAYSCALE)) << name;
  }
  std::string why;
  writeText(dir / "text.png", "hello, not an image");
  EXPECT_FALSE(readImageHeader(dir / "text.png", &why));
  EXPECT_TRUE(contains(why, "not an image nbv reads")) << why;
  EXPECT_FALSE(readImageHeader(dir / "missing.png", &why));
  EXPECT_TRUE(contains(why, "missing.png: no such file")) << why;
}

TEST(ImageReader, RealImagesOfAnyNameAreRead) {
  TempDir dir("image-reader-ok");
  const cv::Mat img(48, 64, CV_8UC1, cv::Scalar(77));
  ASSERT_TRUE(cv::imwrite(dir / "a.png", img));
  ASSERT_TRUE(cv::imwrite(dir / "b.jpg", img));
  ASSERT_TRUE(cv::imwrite(dir / "c.bmp", img));
  fs::copy_file(dir / "a.png", dir / "a_png.tif");
  for (const std::string name : {"a.png", "b.jpg", "c.bmp", "a_png.tif"}) {
    std::string why;
    const auto h = readImageHeader(dir / name, &why);
    ASSERT_TRUE(h) << why;
    EXPECT_EQ(h->width, 64) << name;
    EXPECT_EQ(h->height, 48) << name;
    const auto m = readImage(dir / name, &why, cv::IMREAD_GRAYSCALE);
    ASSERT_TRUE(m) << why;
    EXPECT_EQ(m->cols, 64);
  }
}

TEST(SceneReader, FamilyIdsAndTagCountAreCheckedWhereTheSceneIsRead) {
  TempDir dir("scene-reader");
  const std::string text = readText(test::defaultScenePath());
  const auto tags = text.find("tags:");
  ASSERT_NE(tags, std::string::npos);
  auto expectRefused = [&](const std::string& name, const std::string& body,
                           const std::string& message) {
    writeText(dir / name, body);
    std::string why;
    EXPECT_FALSE(loadScene(dir / name, &why)) << name;
    EXPECT_TRUE(contains(why, message)) << name << ": " << why;
  };
  expectRefused("id.yaml", text.substr(0, tags) + "tags:\n  - { id: 587, x: 0, y: 0 }\n",
                "key 'tags[0].id' is 587, outside family tag36h11 (ids 0..586)");
  std::string family = text;
  family.replace(family.find("family: tag36h11"), 16, "family: tag99h99");
  expectRefused("family.yaml", family, "family 'tag99h99' is not an AprilTag family");
  std::string many = text.substr(0, tags) + "tags:\n";
  for (int i = 0; i <= kMaxSceneTags; ++i)
    many += "  - { id: " + std::to_string(i) + ", x: " + std::to_string(i) + ", y: 0 }\n";
  expectRefused("many.yaml", many, "more than the 256 a scene may hold");
  std::string size0 = text;
  size0.replace(size0.find("tag_size_m: 0.2"), 15, "tag_size_m: 0");
  expectRefused("size0.yaml", size0, "key 'tag_size_m' must be > 0");
  // The largest id of the family is fine.
  std::string why;
  writeText(dir / "ok.yaml", text.substr(0, tags) + "tags:\n  - { id: 586, x: 0, y: 0 }\n");
  EXPECT_TRUE(loadScene(dir / "ok.yaml", &why)) << why;
}

TEST(RigReader, AFullModelWhoseRotationOrTranslationIsImplausibleIsRefused) {
  TempDir dir("rig-model");
  RigFile rf;
  rf.rig.image_width = 640;
  rf.rig.image_height = 480;
  rf.rig.focal_px = 500;
  rf.rig.cx = 320;
  rf.rig.cy = 240;
  rf.rig.baseline_m = 0.05;
  StereoModel m;
  m.K1 = m.K2 = (cv::Mat_<double>(3, 3) << 500, 0, 319.5, 0, 500, 239.5, 0, 0, 1);
  m.D1 = m.D2 = cv::Mat::zeros(1, 5, CV_64F);
  m.image_size = cv::Size(640, 480);
  const cv::Mat along_x = (cv::Mat_<double>(3, 1) << -0.05, 0, 0);
  const cv::Mat rot90 = (cv::Mat_<double>(3, 3) << 0, -1, 0, 1, 0, 0, 0, 0, 1);
  const std::vector<std::tuple<std::string, cv::Mat, cv::Mat, std::string>> cases{
      {"ok", cv::Mat::eye(3, 3, CV_64F), along_x, ""},
      {"twice", 2 * cv::Mat::eye(3, 3, CV_64F), along_x, "R is not a rotation"},
      {"rot90", rot90, along_x, "R turns one camera by 90"},
      {"vertical", cv::Mat::eye(3, 3, CV_64F), (cv::Mat_<double>(3, 1) << 0, -0.05, 0),
       "T is not along the cameras' x axis"}};
  for (const auto& [name, R, T, message] : cases) {
    m.R = R;
    m.T = T;
    rf.model = m;
    std::string why;
    ASSERT_TRUE(saveRigFile(dir / (name + ".yaml"), rf, &why)) << why;
    const auto back = loadRigFile(dir / (name + ".yaml"), &why);
    if (message.empty()) {
      EXPECT_TRUE(back) << why;
    } else {
      EXPECT_FALSE(back) << name;
      EXPECT_TRUE(contains(why, message)) << name << ": " << why;
    }
  }
}

}  // namespace
}  // namespace nbv
