// The library's error contract: `std::string* why` may be null everywhere. Each public entry point
// below is given input it must refuse, once with why = nullptr (it must fail the same way without
// touching the null pointer; the sanitizer pass turns a write through it into a failure) and once
// with a string (to show the call does fail for the reason meant, not for another one).
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "nbv/calib/board.hpp"
#include "nbv/calib/stereo_calibration.hpp"
#include "nbv/detect/tag_family.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/rectify.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/io/yaml_reader.hpp"
#include "nbv/pipeline/closed_loop.hpp"
#include "nbv/pipeline/pair_detection.hpp"
#include "nbv/pipeline/replay.hpp"
#include "nbv/pipeline/session.hpp"
#include "nbv/study/point_study_report.hpp"

namespace nbv {
namespace {

const std::string kMissing = "/nonexistent-nbv-test/nothing";

// Runs `call` with a null why and with a real one: both must fail, the second saying `expect`.
void expectFailsCleanly(const std::string& what, const std::function<bool(std::string*)>& call,
                        const std::string& expect) {
  EXPECT_FALSE(call(nullptr)) << what << " succeeded with why = nullptr";
  std::string why;
  EXPECT_FALSE(call(&why)) << what;
  EXPECT_NE(why.find(expect), std::string::npos) << what << ": " << why;
}

TEST(NullWhy, SessionAndLoopsRefuseBadOptions) {
  SessionOptions bad;
  bad.fusion = Fusion::Subpixel;  // needs Pixels::Subpixel
  bad.pixels = Pixels::Integer;
  expectFailsCleanly(
      "SessionOptions::isValid", [&](std::string* why) { return bad.isValid(why); },
      "subpixel fusion");
  expectFailsCleanly(
      "Session::create", [&](std::string* why) { return Session::create(bad, why) != nullptr; },
      "subpixel fusion");
  SessionOptions dump;
  dump.dump_every = -1;
  expectFailsCleanly(
      "Session::create (dump)",
      [&](std::string* why) { return Session::create(dump, why) != nullptr; }, "dump interval");
  RunOptions run;
  run.steps = 0;
  expectFailsCleanly(
      "runClosedLoop",
      [&](std::string* why) { return runClosedLoop(run, nullptr, nullptr, nullptr, why); },
      "number of frames");
  ReplayOptions replay;
  replay.sequence_dir = kMissing;
  expectFailsCleanly(
      "replaySequence",
      [&](std::string* why) { return replaySequence(replay, nullptr, nullptr, nullptr, why); },
      "nothing");
}

TEST(NullWhy, StudiesRefuseMissingSlices) {
  expectFailsCleanly(
      "mergeStudies (no folder)", [](std::string* why) { return mergeStudies({}, kMissing, why); },
      "no study folder");
  expectFailsCleanly(
      "mergeStudies (missing folder)",
      [](std::string* why) { return mergeStudies({kMissing}, kMissing, why); }, "study.json");
  expectFailsCleanly(
      "writeStudy",
      [](std::string* why) { return writeStudy("/dev/null/study", StudyOptions{}, {}, 0.0, why); },
      "/dev/null/study");
}

TEST(NullWhy, LoadersRefuseMissingFiles) {
  expectFailsCleanly(
      "loadRigFile", [](std::string* why) { return loadRigFile(kMissing, why).has_value(); },
      "nothing");
  expectFailsCleanly(
      "readRig", [](std::string* why) { return readRig(kMissing, {}, nullptr, why).has_value(); },
      "nothing");
  expectFailsCleanly(
      "loadScene", [](std::string* why) { return loadScene(kMissing, why).has_value(); },
      "nothing");
  expectFailsCleanly(
      "SequenceReader::open",
      [](std::string* why) { return SequenceReader::open(kMissing, "", why) != nullptr; },
      "nothing");
  expectFailsCleanly(
      "readPng", [](std::string* why) { return readPng(kMissing, why).has_value(); }, "nothing");
  expectFailsCleanly(
      "readKalibrTarget",
      [](std::string* why) { return calib::readKalibrTarget(kMissing, why).has_value(); },
      "nothing");
  expectFailsCleanly(
      "readDetectionImage",
      [](std::string* why) { return readDetectionImage(kMissing + ".jpg", why).has_value(); },
      "nothing");
  expectFailsCleanly(
      "parseYaml",
      [](std::string* why) { return parseYaml("a: 1\n\tb: 2\n", "x.yaml", why).has_value(); },
      "x.yaml: corrupt YAML: line 2");
}

TEST(NullWhy, TagsAndPairDetectionRefuseBadInput) {
  expectFailsCleanly(
      "TagFamily::create (border)",
      [](std::string* why) { return TagFamily::create("tagCircle21h7", 2, why) != nullptr; },
      "tagCircle21h7");
  expectFailsCleanly(
      "checkTagBorder", [](std::string* why) { return checkTagBorder("tag36h11", 0, why); },
      "got 0");
  const cv::Mat small(10, 10, CV_8UC1, cv::Scalar(0));
  expectFailsCleanly(
      "detectStereoPair (image size)",
      [&](std::string* why) {
        return detectStereoPair(small, small, RigFile{}, PairDetectionOptions{}, why).has_value();
      },
      "10x10");
}

TEST(NullWhy, CalibrationAndRectificationRefuseBadInput) {
  expectFailsCleanly(
      "calibrateStereo (no views)",
      [](std::string* why) {
        return calib::calibrateStereo({}, calib::BoardSpec{}, calib::CalibrationOptions{}, why)
            .has_value();
      },
      "no stereo pairs");
  std::vector<calib::StereoImages> empty_images(1);
  empty_images[0].left_name = "l.png";
  expectFailsCleanly(
      "calibrateStereo (empty image)",
      [&](std::string* why) {
        return calib::calibrateStereo(empty_images, calib::BoardSpec{}, calib::CalibrationOptions{},
                                      why)
            .has_value();
      },
      "l.png: empty image");
  expectFailsCleanly(
      "loadStereoPairs",
      [](std::string* why) { return calib::loadStereoPairs({}, {}, why).has_value(); },
      "no images");
  expectFailsCleanly(
      "Rectifier::create",
      [](std::string* why) {
        return Rectifier::create(StereoModel{}, cv::Size(0, 0), why).has_value();
      },
      "not positive");
}

}  // namespace
}  // namespace nbv
