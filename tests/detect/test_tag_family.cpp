#include <gtest/gtest.h>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/tag_family.hpp"

#include <algorithm>
#include <opencv2/imgproc.hpp>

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
       {"tag36h11", "tag36h10", "tag25h9", "tag16h5", "tagStandard41h12", "tagStandard52h13",
        "tagCircle21h7", "tagCircle49h12", "tagCustom48h12", "tag99h1", "Tag36h11"}) {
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

TEST(TagFamily, EveryShippedFamilyIsKnown) {
  for (const char* name :
       {"tag36h11", "tag36h10", "tag25h9", "tag16h5", "tagCircle21h7", "tagCircle49h12",
        "tagCustom48h12", "tagStandard41h12", "tagStandard52h13"}) {
    const auto f = TagFamily::create(name, nullptr);
    ASSERT_NE(f, nullptr) << name;
    EXPECT_EQ(f->borderBits(), 1);
    EXPECT_EQ(f->bitmap(0).rows, f->totalWidth()) << name;
  }
}

// The 2-bit variant: the stock bitmap with the black ring one bit wider, the same data bits.
TEST(TagFamily, TwoBitBorderWidensTheBlackRingAndKeepsTheData) {
  for (const char* name : {"tag36h11", "tag36h10", "tag25h9", "tag16h5"}) {
    const auto stock = TagFamily::create(name, nullptr);
    std::string why;
    const auto wide = TagFamily::create(name, 2, &why);
    ASSERT_NE(wide, nullptr) << why;
    EXPECT_EQ(wide->borderBits(), 2);
    EXPECT_EQ(wide->count(), stock->count());
    EXPECT_EQ(wide->widthAtBorder(), stock->widthAtBorder() + 2);
    EXPECT_EQ(wide->totalWidth(), stock->totalWidth() + 2);
    EXPECT_NE(wide->describe().find("2-bit"), std::string::npos);
    for (int id : {0, stock->count() / 2, stock->count() - 1}) {
      const cv::Mat a = stock->bitmap(id), b = wide->bitmap(id);
      const int n = b.rows;
      ASSERT_EQ(n, a.rows + 2);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const int ring = std::min(std::min(i, j), std::min(n - 1 - i, n - 1 - j));
          if (ring == 0)
            EXPECT_EQ(b.at<uint8_t>(i, j), 255) << name << " white ring";
          else if (ring <= 2)
            EXPECT_EQ(b.at<uint8_t>(i, j), 0) << name << " black ring " << i << "," << j;
          else  // the data bits, one bit further in than in the stock bitmap
            EXPECT_EQ(b.at<uint8_t>(i, j), a.at<uint8_t>(i - 1, j - 1)) << name << " data";
        }
    }
  }
  EXPECT_EQ(TagFamily::create("tag36h11", 2, nullptr)->bitmap(0).rows, 12);
}

TEST(TagFamily, BadBordersAreRefusedNamingTheValues) {
  std::string why;
  EXPECT_EQ(TagFamily::create("tag36h11", 0, &why), nullptr);
  EXPECT_NE(why.find("got 0"), std::string::npos) << why;
  EXPECT_EQ(TagFamily::create("tag36h11", 3, &why), nullptr);
  EXPECT_NE(why.find("got 3"), std::string::npos) << why;
  EXPECT_EQ(TagFamily::create("tagStandard41h12", 2, &why), nullptr);
  EXPECT_NE(why.find("tagStandard41h12"), std::string::npos) << why;
  EXPECT_NE(why.find("tag36h11"), std::string::npos) << why;  // names the families it fits
  EXPECT_EQ(TagFamily::create("tagCircle21h7", 2, nullptr), nullptr);
  DetectorOptions o;
  o.border_bits = 2;
  EXPECT_TRUE(o.isValid(&why)) << why;
  o.border_bits = 5;
  EXPECT_FALSE(o.isValid(&why));
  EXPECT_NE(why.find("5"), std::string::npos) << why;
  o.border_bits = 2;
  o.family = "tagCustom48h12";
  EXPECT_FALSE(AprilTagDetector::create(o, &why));
  EXPECT_NE(why.find("tagCustom48h12"), std::string::npos) << why;
}

/// A tag's bitmap drawn at `px_per_bit` on a grey background, the black square's top-left corner
/// at (offset, offset): the true centre is offset + width_at_border * px_per_bit / 2.
cv::Mat drawTag(const TagFamily& f, int id, int px_per_bit, int offset) {
  cv::Mat big;
  cv::resize(f.bitmap(id), big, cv::Size(), px_per_bit, px_per_bit, cv::INTER_NEAREST);
  cv::Mat img(big.rows + 2 * offset, big.cols + 2 * offset, CV_8UC1, cv::Scalar(128));
  const int ring = (f.totalWidth() - f.widthAtBorder()) / 2 * px_per_bit;
  big.copyTo(img(cv::Rect(offset - ring, offset - ring, big.cols, big.rows)));
  return img;
}

// Each border is decoded by its own variant only, near the true centre (an aliased drawing: the
// accuracy on rendered tags is tests/render's GroundTruth.TwoBitBorder...).
TEST(AprilTagDetector, EachBorderIsDecodedByItsVariantOnly) {
  for (int bits : {1, 2}) {
    const auto f = TagFamily::create("tag36h11", bits, nullptr);
    const cv::Mat img = drawTag(*f, 42, 8, 40);
    const double centre = 40 + 0.5 * f->widthAtBorder() * 8;
    for (int det_bits : {1, 2}) {
      DetectorOptions o;
      o.border_bits = det_bits;
      std::string why;
      const auto det = AprilTagDetector::create(o, &why);
      ASSERT_NE(det, nullptr) << why;
      const auto tags = det->detect(img);
      if (det_bits == bits) {
        ASSERT_EQ(tags.size(), 1u) << bits << "-bit tag";
        EXPECT_EQ(tags[0].id, 42);
        EXPECT_NEAR(tags[0].centre.x, centre, 0.3);
        EXPECT_NEAR(tags[0].centre.y, centre, 0.3);
      } else {
        for (const TagDetection& t : tags)
          EXPECT_NE(t.id, 42) << bits << "-bit tag, detector " << det_bits;
      }
    }
  }
}

}  // namespace
}  // namespace nbv
