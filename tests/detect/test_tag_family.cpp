#include <gtest/gtest.h>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_family.hpp"

namespace nbv {
namespace {

TEST(TagFamily, UnknownFamilyIsRefusedNamingIt) {
  std::string why;
  EXPECT_EQ(TagFamily::create("tag99h1", &why), nullptr);
  EXPECT_NE(why.find("tag99h1"), std::string::npos) << why;
  EXPECT_EQ(TagFamily::create("tag99h1", nullptr), nullptr);  // why may be null
}

TEST(TagFamily, BitmapHasAWhiteRingAroundABlackBorder) {
  for (const char* name : {"tag36h11", "tag36h10", "tag25h9", "tag16h5"}) {
    const auto family = TagFamily::create(name, nullptr);
    ASSERT_NE(family, nullptr) << name;
    EXPECT_GT(family->count(), 0);
    const cv::Mat bits = family->bitmap(family->count() - 1);
    ASSERT_EQ(bits.type(), CV_8UC1);
    ASSERT_EQ(bits.rows, bits.cols);
    const int n = bits.rows;
    for (int i = 0; i < n; ++i) {
      EXPECT_EQ(bits.at<uint8_t>(0, i), 255) << name;
      EXPECT_EQ(bits.at<uint8_t>(n - 1, i), 255) << name;
      if (i >= 1 && i < n - 1) {
        EXPECT_EQ(bits.at<uint8_t>(1, i), 0) << name;
        EXPECT_EQ(bits.at<uint8_t>(i, n - 2), 0) << name;
      }
    }
  }
  EXPECT_EQ(TagFamily::create("tag36h11", nullptr)->bitmap(0).rows, 10);
}

// The detector's options and the family module accept the same names: the one list.
TEST(TagFamily, TheListIsWhatCreateAndTheDetectorAccept) {
  for (const std::string name :
       {"tag36h11", "tag36h10", "tag25h9", "tag16h5", "tagStandard41h12"}) {
    const bool listed = tagFamilyList().find(name) != std::string::npos;
    EXPECT_EQ(isTagFamily(name), listed) << name;
    EXPECT_EQ(TagFamily::create(name, nullptr) != nullptr, listed) << name;
    DetectorOptions o;
    o.family = name;
    std::string why;
    EXPECT_EQ(o.isValid(&why), listed) << name << ": " << why;
    if (!listed) {
      EXPECT_NE(why.find(tagFamilyList()), std::string::npos) << why;
    }
  }
}

}  // namespace
}  // namespace nbv
