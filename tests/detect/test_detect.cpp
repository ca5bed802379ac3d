// The AprilTag wrapper (pixel convention, image views) and stereo association with rejections.
#include <gtest/gtest.h>

#include <apriltag/apriltag.h>
#include <apriltag/tag36h11.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/imgproc.hpp>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/detect/tag_tracker.hpp"

using namespace nbv;

namespace {

/// A tag36h11 bitmap scaled by an integer factor `k` (nearest neighbour) and pasted with its
/// top-left corner at pixel (x0, y0) of a gray image. In the contract's convention (pixel i
/// covers [i, i+1)) the tag's centre is exactly (x0 + 5k, y0 + 5k).
cv::Mat syntheticTag(int id, int k, int x0, int y0, cv::Size size) {
  apriltag_family_t* fam = tag36h11_create();
  image_u8_t* im = apriltag_to_image(fam, id);
  const cv::Mat view(im->height, im->width, CV_8UC1, im->buf, static_cast<size_t>(im->stride));
  cv::Mat big;
  cv::resize(view, big, cv::Size(), k, k, cv::INTER_NEAREST);
  std::free(im->buf);  // image_u8_destroy's body (it lives in libapriltag-utils)
  std::free(im);
  tag36h11_destroy(fam);
  cv::Mat img(size, CV_8UC1, cv::Scalar(140));
  big.copyTo(img(cv::Rect(x0, y0, big.cols, big.rows)));
  return img;
}

std::unique_ptr<AprilTagDetector> makeDetector(DetectorOptions o = {}) {
  std::string why;
  auto d = AprilTagDetector::create(o, &why);
  EXPECT_TRUE(d) << why;
  return d;
}

TagDetection det(int id, double u, double margin = 100.0) {
  TagDetection d;
  d.id = id;
  d.centre = cv::Point2d(u, 384.0);
  d.decision_margin = margin;
  return d;
}

const Rejection* findRejection(const StereoFrameResult& r, int id) {
  for (const auto& x : r.rejections)
    if (x.id == id) return &x;
  return nullptr;
}

}  // namespace

TEST(DetectorOptions, DefaultsAreValidAndBadValuesNamed) {
  std::string why;
  EXPECT_TRUE(DetectorOptions{}.isValid(&why)) << why;
  EXPECT_EQ(DetectorOptions{}.family, "tag36h11");
  EXPECT_DOUBLE_EQ(DetectorOptions{}.decimate, 1.0);
  EXPECT_EQ(DetectorOptions{}.threads, 1);
  EXPECT_TRUE(DetectorOptions{}.refine_edges);
  EXPECT_DOUBLE_EQ(DetectorOptions{}.sharpening, 0.25);
  struct Case {
    DetectorOptions o;
    const char* name;
  };
  std::vector<Case> cases(7);
  cases[0].o.family = "tag99h1", cases[0].name = "family";
  cases[1].o.decimate = 0.5, cases[1].name = "decimate";
  cases[2].o.threads = 0, cases[2].name = "threads";
  cases[3].o.sharpening = -1, cases[3].name = "sharpening";
  cases[4].o.blur_sigma = -0.1, cases[4].name = "blur_sigma";
  cases[5].o.max_hamming = 3, cases[5].name = "max_hamming";
  cases[6].o.min_decision_margin = -5, cases[6].name = "min_decision_margin";
  for (const Case& c : cases) {
    why.clear();
    EXPECT_FALSE(c.o.isValid(&why)) << c.name;
    EXPECT_NE(why.find(c.name), std::string::npos) << why;
    EXPECT_FALSE(AprilTagDetector::create(c.o, &why)) << c.name;
  }
}

TEST(Detector, CentreUsesThePixelCentreConvention) {
  // Axis-aligned tags whose exact centre is known: the library's coordinates must already be
  // the contract's (pixel i covers [i, i+1)); an integer-centred convention would be 0.5 off.
  // Pure step edges leave the sub-pixel fit a bias of up to ~0.2 px, hence the 0.25 px bound.
  auto d = makeDetector();
  for (int k : {6, 9, 15}) {
    for (int x0 : {100, 137}) {
      const int y0 = 71;
      const cv::Mat img = syntheticTag(7, k, x0, y0, cv::Size(400, 300));
      const auto dets = d->detect(img);
      ASSERT_EQ(dets.size(), 1u) << "k " << k;
      EXPECT_EQ(dets[0].id, 7);
      EXPECT_EQ(dets[0].hamming, 0);
      EXPECT_NEAR(dets[0].centre.x, x0 + 5.0 * k, 0.25) << "k " << k;
      EXPECT_NEAR(dets[0].centre.y, y0 + 5.0 * k, 0.25) << "k " << k;
      // Corners of the black square: 1 bit inside the white border.
      for (const auto& c : dets[0].corners) {
        EXPECT_NEAR(std::abs(c.x - (x0 + 5.0 * k)), 4.0 * k, 0.3);
        EXPECT_NEAR(std::abs(c.y - (y0 + 5.0 * k)), 4.0 * k, 0.3);
      }
      EXPECT_GT(dets[0].decision_margin, 100.0);
    }
  }
}

TEST(Detector, ImageViewFollowsStepForRoisAndColour) {
  auto d = makeDetector();
  const cv::Mat img = syntheticTag(3, 10, 150, 90, cv::Size(480, 320));
  const auto full = d->detect(img);
  ASSERT_EQ(full.size(), 1u);
  // A ROI shares the pixels with a row step larger than its width.
  const cv::Rect roi(41, 23, 350, 260);
  const cv::Mat sub = img(roi);
  ASSERT_FALSE(sub.isContinuous());
  const auto part = d->detect(sub);
  ASSERT_EQ(part.size(), 1u);
  // The same pixels seen through the view: the same tag, shifted by the ROI origin (the
  // library's 4x4 threshold tiles start at the new origin, so the fit may move by hundredths).
  EXPECT_NEAR(part[0].centre.x + roi.x, full[0].centre.x, 0.05);
  EXPECT_NEAR(part[0].centre.y + roi.y, full[0].centre.y, 0.05);
  cv::Mat bgr;
  cv::cvtColor(img, bgr, cv::COLOR_GRAY2BGR);
  const auto colour = d->detect(bgr);
  ASSERT_EQ(colour.size(), 1u);
  EXPECT_NEAR(colour[0].centre.x, full[0].centre.x, 1e-9);
  EXPECT_TRUE(d->detect(cv::Mat()).empty());
  EXPECT_TRUE(d->detect(cv::Mat(100, 100, CV_8UC1, cv::Scalar(128))).empty());
}

TEST(Detector, RepeatedDetectionIsIdenticalAndLeavesTheImageUntouched) {
  // The C library blurs its input in place when quad_sigma != 0 at decimate 1; the wrapper
  // must shield the caller's image from that.
  DetectorOptions o;
  ASSERT_GT(o.blur_sigma, 0.0);
  auto d = makeDetector(o);
  const cv::Mat img = syntheticTag(21, 10, 120, 60, cv::Size(400, 300));
  const cv::Mat before = img.clone();
  const auto first = d->detect(img);
  ASSERT_EQ(first.size(), 1u);
  for (int k = 0; k < 20; ++k) {
    const auto again = d->detect(img);
    ASSERT_EQ(again.size(), 1u);
    EXPECT_EQ(again[0].centre, first[0].centre);
  }
  EXPECT_EQ(cv::norm(img, before, cv::NORM_INF), 0.0);
}

// The tracker finds a tag that moved a few pixels in its window around the last detection, where
// the whole-image detector finds it; a vanished tag sends it back to the whole
// image, and so does the full_every-th frame.
TEST(TagTracker, WindowDetectionMatchesTheWholeImageAndFallsBackWhenLost) {
  const auto detector = makeDetector();
  TrackerOptions o;
  o.full_every = 4;
  TagTracker tracker(*detector, o);
  const cv::Size size(320, 240);
  const std::vector<TagDetection> first = tracker.detect(syntheticTag(3, 4, 100, 80, size));
  ASSERT_EQ(first.size(), 1u);
  EXPECT_EQ(tracker.fullDetections(), 1);
  for (int shift : {2, 5}) {
    const cv::Mat moved = syntheticTag(3, 4, 100 + shift, 80 + shift, size);
    const std::vector<TagDetection> tracked = tracker.detect(moved), full = detector->detect(moved);
    ASSERT_EQ(tracked.size(), 1u);
    ASSERT_EQ(full.size(), 1u);
    EXPECT_EQ(tracked[0].id, 3);
    // Not bit-identical (the window changes the detector's quad fit a little), but within
    // a tenth of a pixel.
    EXPECT_LT(cv::norm(tracked[0].centre - full[0].centre), 0.1) << "shift " << shift;
  }
  EXPECT_EQ(tracker.fullDetections(), 1);
  EXPECT_EQ(tracker.windowDetections(), 2);
  EXPECT_TRUE(tracker.detect(cv::Mat(size, CV_8UC1, cv::Scalar(140))).empty());  // lost
  EXPECT_EQ(tracker.fullDetections(), 2);
  tracker.detect(syntheticTag(3, 4, 100, 80, size));  // nothing to track: the whole image
  EXPECT_EQ(tracker.fullDetections(), 3);
  for (int k = 1; k < o.full_every; ++k) tracker.detect(syntheticTag(3, 4, 100, 80, size));
  EXPECT_EQ(tracker.fullDetections(), 3);  // windows in between
  tracker.detect(syntheticTag(3, 4, 100, 80, size));
  EXPECT_EQ(tracker.fullDetections(), 4);  // the full_every-th frame after the last full one
}

TEST(Association, GoodPairUsesMeasureColumns) {
  const StereoRig rig;
  const PixelNoise noise;
  Pose2 pose;
  pose.r = Vec2(0.3, -0.2);
  pose.theta = 0.4;
  const auto res = associate({det(4, 530.3)}, {det(4, 505.8)}, rig, noise, pose, nullptr, 30.0);
  ASSERT_EQ(res.measurements.size(), 1u);
  EXPECT_TRUE(res.rejections.empty());
  const auto direct = measureColumns(rig, noise, pose, 530.3, 505.8);
  ASSERT_TRUE(direct);
  EXPECT_EQ(res.measurements[0].id, 4);
  EXPECT_EQ(res.measurements[0].m.x_G, direct->x_G);
  EXPECT_EQ(res.measurements[0].m.U_G, direct->U_G);
  EXPECT_DOUBLE_EQ(res.measurements[0].m.x_left, quantize(530.3) - rig.cx);
}

TEST(Association, EveryRejectionHasItsReason) {
  const StereoRig rig;
  const PixelNoise noise;
  const Pose2 pose;
  const std::vector<int> known = {1, 2, 3, 4, 5, 6};
  const std::vector<TagDetection> left = {
      det(1, 600.0),        // only left
      det(2, 500.2),        // disparity <= 0 after quantization (same pixel as right)
      det(3, 510.0),        // twice in the left image
      det(3, 700.0),        //
      det(9, 520.0),        // not in the scene
      det(5, 530.0, 12.0),  // low margin
      det(6, 540.0),        // good
  };
  const std::vector<TagDetection> right = {
      det(2, 500.9), det(3, 490.0), det(9, 500.0), det(5, 510.0), det(6, 520.0), det(4, 300.0),
  };
  const auto res = associate(left, right, rig, noise, pose, &known, 30.0);
  ASSERT_EQ(res.measurements.size(), 1u);
  EXPECT_EQ(res.measurements[0].id, 6);
  ASSERT_EQ(res.rejections.size(), 6u);
  struct Expect {
    int id;
    RejectReason reason;
    const char* name;
    const char* detail;
  };
  const Expect expected[] = {
      {1, RejectReason::OneImageOnly, "one_image_only", "left image only"},
      {2, RejectReason::NonPositiveDisparity, "non_positive_disparity", "disparity"},
      {3, RejectReason::DuplicateId, "duplicate_id", "2 times in the left"},
      {4, RejectReason::OneImageOnly, "one_image_only", "right image only"},
      {5, RejectReason::LowMargin, "low_margin", "12"},
      {9, RejectReason::UnknownId, "unknown_id", "not in the scene"},
  };
  for (const Expect& e : expected) {
    const Rejection* r = findRejection(res, e.id);
    ASSERT_NE(r, nullptr) << "id " << e.id;
    EXPECT_EQ(r->reason, e.reason) << "id " << e.id << ": " << r->detail;
    EXPECT_STREQ(toString(r->reason), e.name);
    EXPECT_NE(r->detail.find(e.detail), std::string::npos) << r->detail;
  }
  // Without a scene any id is accepted.
  const auto any = associate({det(9, 520.0)}, {det(9, 500.0)}, rig, noise, pose, nullptr, 30.0);
  EXPECT_EQ(any.measurements.size(), 1u);
  // A negative disparity is rejected, never triangulated.
  const auto neg = associate({det(8, 400.0)}, {det(8, 420.0)}, rig, noise, pose, nullptr, 30.0);
  ASSERT_EQ(neg.rejections.size(), 1u);
  EXPECT_EQ(neg.rejections[0].reason, RejectReason::NonPositiveDisparity);
  EXPECT_TRUE(neg.measurements.empty());
}

// A square detection of half-size h about (u, 384).
TagDetection squareDet(int id, double u, double h) {
  TagDetection d = det(id, u);
  d.corners = {cv::Point2d(u - h, 384 - h), cv::Point2d(u + h, 384 - h),
               cv::Point2d(u + h, 384 + h), cv::Point2d(u - h, 384 + h)};
  return d;
}

TEST(Association, TagCutByTheImageEdgeIsRejectedAtImageBorder) {
  const StereoRig rig;  // 1024 x 768
  const PixelNoise noise;
  const Pose2 pose;
  // The left detection's right corners 7 px from the right edge: its white border (46 / 8 =
  // 5.75 px) ends 1.25 px from the edge.
  const auto cut = associate({squareDet(5, 994.0, 23.0)}, {squareDet(5, 974.0, 23.0)}, rig, noise,
                             pose, nullptr, 30.0, 2.0);
  ASSERT_EQ(cut.rejections.size(), 1u);
  EXPECT_EQ(cut.rejections[0].reason, RejectReason::AtImageBorder);
  EXPECT_STREQ(toString(cut.rejections[0].reason), "at_image_border");
  EXPECT_NE(cut.rejections[0].detail.find("left 1.25 px"), std::string::npos)
      << cut.rejections[0].detail;
  EXPECT_TRUE(cut.measurements.empty());
  // Clear of the edge, or with the check off (0 px), the same pair is measured.
  EXPECT_EQ(associate({squareDet(5, 990.0, 23.0)}, {squareDet(5, 960.0, 23.0)}, rig, noise, pose,
                      nullptr, 30.0, 2.0)
                .measurements.size(),
            1u);
  EXPECT_EQ(associate({squareDet(5, 994.0, 23.0)}, {squareDet(5, 974.0, 23.0)}, rig, noise, pose,
                      nullptr, 30.0, 0.0)
                .measurements.size(),
            1u);
}

// Tag 7 (half-size 40 px, disparity 30 px: nearer) left of tag 3 (half-size 20 px, disparity
// 20 px), so they are closest in the left image. Tag 7's white border reaches 50 px from its
// centre, tag 3's black square 20 px (and the 2 px margin) from its.
TEST(Association, TagPartlyHiddenByANearerTagIsRejectedOverlapsTag) {
  const StereoRig rig;
  const PixelNoise noise;
  const Pose2 pose;
  auto pair = [&](double gap_px) {  // the left image's centre distance minus 50 + 20 px
    const double u3 = 500.0, u7 = u3 - 70.0 - gap_px;
    return associate({squareDet(3, u3, 20.0), squareDet(7, u7, 40.0)},
                     {squareDet(3, u3 - 20.0, 20.0), squareDet(7, u7 - 30.0, 40.0)}, rig, noise,
                     pose, nullptr, 30.0, 2.0);
  };
  // Tag 7's plate 1 px over tag 3's black square (and within the margin): the farther tag 3 is
  // set aside, the nearer tag 7 is measured.
  const auto hidden = pair(-1.0);
  ASSERT_EQ(hidden.rejections.size(), 1u);
  EXPECT_EQ(hidden.rejections[0].id, 3);
  EXPECT_EQ(hidden.rejections[0].reason, RejectReason::OverlapsTag);
  EXPECT_STREQ(toString(hidden.rejections[0].reason), "overlaps_tag");
  EXPECT_NE(hidden.rejections[0].detail.find("tag 7"), std::string::npos)
      << hidden.rejections[0].detail;
  ASSERT_EQ(hidden.measurements.size(), 1u);
  EXPECT_EQ(hidden.measurements[0].id, 7);
  // 1 px inside the margin still counts; 3 px clear of the black square does not.
  EXPECT_EQ(pair(1.0).rejections.size(), 1u);
  EXPECT_EQ(pair(3.0).measurements.size(), 2u);
  // Without the depth order (tag 7 in the left image only), tag 3 cannot be trusted either.
  const auto unknown = associate({squareDet(3, 500.0, 20.0), squareDet(7, 431.0, 40.0)},
                                 {squareDet(3, 480.0, 20.0)}, rig, noise, pose, nullptr, 30.0, 2.0);
  ASSERT_EQ(unknown.rejections.size(), 2u);
  EXPECT_EQ(findRejection(unknown, 3)->reason, RejectReason::OverlapsTag);
  EXPECT_EQ(findRejection(unknown, 7)->reason, RejectReason::OneImageOnly);
}

TEST(Association, DetectedPairEndsInTheSameMeasurement) {
  // Two synthetic images with the same tag shifted by 12 px: detect + associate gives the
  // measurement of measureColumns on the detected centres.
  auto d = makeDetector();
  const cv::Mat left = syntheticTag(11, 8, 212, 120, cv::Size(512, 384));
  const cv::Mat right = syntheticTag(11, 8, 200, 120, cv::Size(512, 384));
  StereoRig rig;
  rig.image_width = 512;
  rig.image_height = 384;
  rig.cx = 256;
  rig.cy = 192;
  const Pose2 pose;
  const auto res = measureStereoPair(*d, left, right, rig, PixelNoise{}, pose, nullptr);
  ASSERT_EQ(res.measurements.size(), 1u);
  const auto& m = res.measurements[0];
  EXPECT_NEAR(m.left.centre.x - m.right.centre.x, 12.0, 0.05);
  const auto direct = measureColumns(rig, PixelNoise{}, pose, m.left.centre.x, m.right.centre.x);
  ASSERT_TRUE(direct);
  EXPECT_EQ(m.m.p_cam, direct->p_cam);
  EXPECT_NEAR(m.m.p_cam.y(), rig.baseline_m * rig.focal_px / 12.0, 1e-9);
}

// Issue 21: 1x1 and 2x2 images, or --decimate 500, made the AprilTag library read outside its
// buffers (SIGSEGV). The size layer refuses them before the library is called.
TEST(DetectableSize, SaysWhichLimitASizeBreaks) {
  std::string why;
  EXPECT_TRUE(checkDetectableSize(1024, 768, 1.0, &why)) << why;
  EXPECT_TRUE(checkDetectableSize(kMinDetectSide, kMinDetectSide, 1.0, &why)) << why;
  EXPECT_TRUE(checkDetectableSize(4096, 4096, kMaxDecimate, &why)) << why;
  EXPECT_FALSE(checkDetectableSize(2, 2, 1.0, &why));
  EXPECT_EQ(why,
            "image 2x2 px is below the detector's minimum of 16 px per side after decimation by 1");
  EXPECT_FALSE(checkDetectableSize(1024, 768, 500.0, &why));
  EXPECT_EQ(why, "decimate must be in [1, 8], got 500");
  EXPECT_FALSE(checkDetectableSize(64, 48, 4.0, &why));  // 12 px rows after decimation
  EXPECT_FALSE(checkDetectableSize(4097, 4096, 1.0, &why));
  EXPECT_TRUE(why.find("larger than the detector takes") != std::string::npos) << why;
  EXPECT_FALSE(checkDetectableSize(16, 16, std::nan(""), nullptr));
}

TEST(DetectableSize, TinyImagesAndHugeDecimationGiveNoDetectionsAndNoCrash) {
  const auto det = AprilTagDetector::create(DetectorOptions{}, nullptr);
  ASSERT_TRUE(det);
  for (int side : {1, 2, 3, 15})
    EXPECT_TRUE(det->detect(cv::Mat(side, side, CV_8UC1, cv::Scalar(128))).empty()) << side;
  DetectorOptions o;
  o.decimate = 500;
  EXPECT_FALSE(o.isValid(nullptr));
  EXPECT_FALSE(AprilTagDetector::create(o, nullptr));
  o.decimate = kMaxDecimate;
  const auto coarse = AprilTagDetector::create(o, nullptr);
  ASSERT_TRUE(coarse);
  // 64 px at decimation 8 leaves 8 px: refused, no detections.
  EXPECT_TRUE(coarse->detect(cv::Mat(64, 64, CV_8UC1, cv::Scalar(128))).empty());
}
