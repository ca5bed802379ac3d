// Scenes, the OSMesa renderer and the image front end on rendered ground truth.
#include <gtest/gtest.h>

#include <unistd.h>
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>

#include "nbv/detect/apriltag_detector.hpp"
#include "nbv/detect/stereo_association.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/scene_file.hpp"
#include "nbv/render/camera_renderer.hpp"
#include "nbv/scene/scene_layout.hpp"
#include "nbv_test/data.hpp"

using namespace nbv;

namespace {

const std::string kDefaultScene = nbv::test::defaultScenePath();

Scene defaultScene() {
  std::string why;
  auto s = loadScene(kDefaultScene, &why);
  EXPECT_TRUE(s.has_value()) << why;
  return s ? *s : Scene{};
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("nbv_test_render_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

void writeFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

const TagDetection* findDetection(const std::vector<TagDetection>& dets, int id) {
  for (const auto& d : dets)
    if (d.id == id) return &d;
  return nullptr;
}

/// One renderer per test binary: context creation uploads textures, so share it where possible.
CameraRenderer& defaultRenderer() {
  static std::unique_ptr<CameraRenderer> r = [] {
    std::string why;
    auto out = CameraRenderer::create(defaultScene(), &why);
    EXPECT_TRUE(out) << why;
    return out;
  }();
  return *r;
}

AprilTagDetector& detector() {
  static std::unique_ptr<AprilTagDetector> d = [] {
    std::string why;
    auto out = AprilTagDetector::create(DetectorOptions{}, &why);
    EXPECT_TRUE(out) << why;
    return out;
  }();
  return *d;
}

}  // namespace

// ---------------------------------------------------------------- scenes

TEST(SceneFile, DefaultSceneIsThePapersSetUp) {
  const Scene s = defaultScene();
  ASSERT_EQ(s.tags.size(), 4u);
  EXPECT_EQ(s.family, "tag36h11");
  EXPECT_DOUBLE_EQ(s.start.r.x(), -1.5);
  EXPECT_DOUBLE_EQ(s.start.r.y(), 0.0);
  EXPECT_DOUBLE_EQ(s.start.theta, 0.0);
  EXPECT_EQ(s.rig.image_width, 1024);
  EXPECT_EQ(s.rig.image_height, 768);
  EXPECT_NEAR(s.rig.focal_px, 512.0 / std::tan(35.0 * kPi / 180.0), 1e-3);
  EXPECT_DOUBLE_EQ(s.rig.baseline_m, 0.05);
  for (const SceneTag& t : s.tags) {
    EXPECT_LT(t.position.norm(), 1.0) << "tag " << t.id;
    // No yaw in the file: each tag faces the camera start.
    const Vec2 to_cam = s.start.r - t.position;
    EXPECT_NEAR(t.yaw, std::atan2(to_cam.y(), to_cam.x()), 1e-12) << "tag " << t.id;
  }
  std::string why;
  EXPECT_TRUE(checkLayout(s, s.start, &why)) << why;
}

TEST(SceneFile, SaveLoadRoundTrip) {
  Scene s = defaultScene();
  s.name = "roundtrip";
  s.ground_seed = 7;
  s.tags[1].yaw = 2.5;
  s.tags[2].size_m = 0.15;
  const std::string path = tempPath("roundtrip.yaml");
  std::string why;
  ASSERT_TRUE(saveScene(path, s, &why)) << why;
  auto back = loadScene(path, &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->name, "roundtrip");
  EXPECT_EQ(back->ground_seed, 7);
  ASSERT_EQ(back->tags.size(), s.tags.size());
  for (std::size_t i = 0; i < s.tags.size(); ++i) {
    EXPECT_EQ(back->tags[i].id, s.tags[i].id);
    EXPECT_NEAR((back->tags[i].position - s.tags[i].position).norm(), 0.0, 1e-12);
    EXPECT_NEAR(back->tags[i].yaw, s.tags[i].yaw, 1e-12);
    EXPECT_NEAR(back->tags[i].size_m, s.tags[i].size_m, 1e-12);
  }
  EXPECT_NEAR(back->rig.focal_px, s.rig.focal_px, 1e-9);
  std::remove(path.c_str());
}

TEST(SceneFile, RigFileRelativeToScene) {
  const std::string dir = tempPath("rigdir");
  std::filesystem::create_directories(dir);
  RigFile rf;
  rf.rig.image_width = 640;
  rf.rig.image_height = 480;
  rf.rig.focal_px = 500.0;
  rf.rig.cx = 320.0;
  rf.rig.cy = 240.0;
  std::string why;
  ASSERT_TRUE(saveRigFile(dir + "/myrig.yaml", rf, &why)) << why;
  writeFile(dir + "/scene.yaml",
            "%YAML:1.0\n---\nrig_file: myrig.yaml\nstart: {x: 0, y: 0, theta: 0}\n"
            "tags:\n  - {id: 3, x: 2.0, y: 0.1}\n");
  auto s = loadScene(dir + "/scene.yaml", &why);
  ASSERT_TRUE(s) << why;
  EXPECT_EQ(s->rig.image_width, 640);
  EXPECT_DOUBLE_EQ(s->rig.focal_px, 500.0);
  EXPECT_NEAR(s->tags[0].yaw, std::atan2(-0.1, -2.0), 1e-12);
  std::filesystem::remove_all(dir);
}

TEST(SceneFile, ErrorsNameTheFileAndKey) {
  std::string why;
  EXPECT_FALSE(loadScene("/nonexistent/dir/scene.yaml", &why));
  EXPECT_NE(why.find("/nonexistent/dir/scene.yaml"), std::string::npos) << why;

  const std::string path = tempPath("bad.yaml");
  struct Case {
    std::string text, key;
  };
  const Case cases[] = {
      {"%YAML:1.0\n---\ntags:\n  - {id: 0, x: 1, y: 0}\n", "start"},
      {"%YAML:1.0\n---\nstart: {x: 0, y: 0, theta: 0}\ntags:\n  - {id: 0, y: 0}\n", "tags[0].x"},
      {"%YAML:1.0\n---\nstart: {x: 0, y: 0, theta: 0}\ntags:\n  - {id: 0, x: 1, y: 0}\n"
       "  - {id: 0, x: 2, y: 0}\n",
       "twice"},
      {"%YAML:1.0\n---\nstart: {x: 0, y: 0}\ntags:\n  - {id: 0, x: 1, y: 0}\n", "start.theta"},
      {"%YAML:1.0\n---\nstart: {x: 0, y: 0, theta: 0}\nrig: {image_width: 640}\ntags:\n"
       "  - {id: 0, x: 1, y: 0}\n",
       "rig.image_height"},
      {"%YAML:1.0\n---\nstart: {x: 0, y: 0, theta: 0}\nrig_file: missing_rig.yaml\ntags:\n"
       "  - {id: 0, x: 1, y: 0}\n",
       "missing_rig.yaml"},
      {"%YAML:1.0\n---\nstart: {x: 0, y: 0, theta: 0}\n", "tags"},
  };
  for (const Case& c : cases) {
    writeFile(path, c.text);
    why.clear();
    EXPECT_FALSE(loadScene(path, &why)) << c.text;
    EXPECT_NE(why.find(path), std::string::npos) << why;
    EXPECT_NE(why.find(c.key), std::string::npos) << "expected '" << c.key << "' in: " << why;
  }
  std::remove(path.c_str());
}

TEST(RandomScene, DeterministicValidAndInTheUnitCircle) {
  RandomSceneOptions o;
  o.n_targets = 4;
  o.seed = 42;
  std::string why;
  auto a = randomScene(o, paperBaseScene(), &why);
  ASSERT_TRUE(a) << why;
  auto b = randomScene(o, paperBaseScene(), &why);
  ASSERT_TRUE(b) << why;
  ASSERT_EQ(a->tags.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(a->tags[i].position, b->tags[i].position);
  o.seed = 43;
  auto c = randomScene(o, paperBaseScene(), &why);
  ASSERT_TRUE(c) << why;
  EXPECT_NE(a->tags[0].position, c->tags[0].position);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    o.seed = seed;
    auto s = randomScene(o, paperBaseScene(), &why);
    ASSERT_TRUE(s) << why;
    EXPECT_DOUBLE_EQ(s->start.r.x(), -1.5);
    EXPECT_DOUBLE_EQ(s->start.theta, 0.0);
    for (const SceneTag& t : s->tags) EXPECT_LE(t.position.norm(), 1.0);
    EXPECT_TRUE(checkLayout(*s, s->start, &why)) << why;
  }
}

TEST(RandomScene, ImpossibleRequestsFailWithReason) {
  RandomSceneOptions o;
  o.n_targets = 0;
  std::string why;
  EXPECT_FALSE(randomScene(o, paperBaseScene(), &why));
  EXPECT_NE(why.find("targets"), std::string::npos) << why;
  o.n_targets = 60;  // 60 tags of 20 cm cannot be mutually unoccluded in the unit circle
  o.max_attempts = 200;
  EXPECT_FALSE(randomScene(o, paperBaseScene(), &why));
  EXPECT_NE(why.find("200 attempts"), std::string::npos) << why;
}

TEST(Layout, DetectsOcclusionAndOutOfView) {
  Scene s = defaultScene();
  std::string why;
  Scene hidden = s;
  // Tag 1 on the line of sight through tag 3, farther away.
  hidden.tags[1].position = s.start.r + 1.8 * (s.tags[3].position - s.start.r).normalized();
  EXPECT_FALSE(checkLayout(hidden, hidden.start, &why));
  EXPECT_NE(why.find("occlude"), std::string::npos) << why;
  Scene outside = s;
  outside.tags[0].position = Vec2(-1.4, 1.0);  // far to the left of the field of view
  outside.tags[0].yaw = -kPi / 2;              // facing the camera, which does not see it
  EXPECT_FALSE(checkLayout(outside, outside.start, &why));
  EXPECT_NE(why.find("field of view"), std::string::npos) << why;
}

// ---------------------------------------------------------------- renderer

TEST(Renderer, SizeTypeAndUprightOrientation) {
  const Scene s = defaultScene();
  cv::Mat img;
  std::string why;
  ASSERT_TRUE(defaultRenderer().render(s.start, Eye::Left, &img, &why)) << why;
  EXPECT_EQ(img.type(), CV_8UC1);
  EXPECT_EQ(img.cols, 1024);
  EXPECT_EQ(img.rows, 768);
  // Upright: the sky (uniform background) is at the top, the textured ground at the bottom.
  const cv::Mat top = img.rowRange(0, 100), bottom = img.rowRange(668, 768);
  cv::Scalar mean_top, sd_top, mean_bottom, sd_bottom;
  cv::meanStdDev(top, mean_top, sd_top);
  cv::meanStdDev(bottom, mean_bottom, sd_bottom);
  EXPECT_NEAR(mean_top[0], 255.0 * s.background_gray, 1.0);
  EXPECT_LT(sd_top[0], 0.5);
  EXPECT_GT(sd_bottom[0], 5.0);
}

TEST(Renderer, TagLeftOfAxisAppearsInLeftHalf) {
  // One tag 2 m ahead and 0.4 m to the left (north of a camera facing east).
  Scene s;
  s.start.r = Vec2(0, 0);
  s.start.theta = 0.0;
  SceneTag t;
  t.id = 5;
  t.position = Vec2(2.0, 0.4);
  t.yaw = kPi;
  s.tags = {t};
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  ASSERT_TRUE(r) << why;
  cv::Mat img;
  ASSERT_TRUE(r->render(s.start, Eye::Left, &img, &why)) << why;
  const auto dets = detector().detect(img);
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_EQ(dets[0].id, 5);
  EXPECT_LT(dets[0].centre.x, 512.0);
  EXPECT_NEAR(dets[0].centre.y, 384.0, 0.35);
  // Turning the camera left (counter-clockwise) moves the tag to the right half.
  Pose2 turned = s.start;
  turned.theta = 0.5;
  ASSERT_TRUE(r->render(turned, Eye::Left, &img, &why)) << why;
  const auto dets2 = detector().detect(img);
  ASSERT_EQ(dets2.size(), 1u);
  EXPECT_GT(dets2[0].centre.x, 512.0);
}

TEST(Renderer, SamePoseRenderedTwiceIsIdentical) {
  const Scene s = defaultScene();
  cv::Mat a, b, c;
  std::string why;
  Pose2 p = s.start;
  p.r += Vec2(0.1, -0.05);
  p.theta = 0.07;
  ASSERT_TRUE(defaultRenderer().render(p, Eye::Right, &a, &why)) << why;
  ASSERT_TRUE(defaultRenderer().render(s.start, Eye::Left, &c, &why)) << why;
  ASSERT_TRUE(defaultRenderer().render(p, Eye::Right, &b, &why)) << why;
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  // A second context renders the same pixels.
  auto other = CameraRenderer::create(s, &why);
  ASSERT_TRUE(other) << why;
  ASSERT_TRUE(other->render(p, Eye::Right, &c, &why)) << why;
  EXPECT_EQ(cv::norm(a, c, cv::NORM_INF), 0.0);
}

TEST(Renderer, StereoPairParallelMatchesSequential) {
  const Scene s = defaultScene();
  std::string why;
  auto seq = StereoRenderer::create(s, false, &why);
  ASSERT_TRUE(seq) << why;
  auto par = StereoRenderer::create(s, true, &why);
  ASSERT_TRUE(par) << why;
  cv::Mat l1, r1, l2, r2;
  ASSERT_TRUE(seq->render(s.start, &l1, &r1, &why)) << why;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(par->render(s.start, &l2, &r2, &why)) << why;
    EXPECT_EQ(cv::norm(l1, l2, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(r1, r2, cv::NORM_INF), 0.0);
  }
  EXPECT_GT(cv::norm(l1, r1, cv::NORM_INF), 0.0);  // the eyes differ
}

TEST(Renderer, ClearErrors) {
  std::string why;
  Scene huge;
  huge.rig.image_width = 100000;
  huge.rig.image_height = 16;
  huge.rig.cx = 50000;
  huge.rig.cy = 8;
  EXPECT_FALSE(CameraRenderer::create(huge, &why));
  EXPECT_NE(why.find("100000x16"), std::string::npos) << why;

  Scene bad_rig;
  bad_rig.rig.focal_px = -1.0;
  EXPECT_FALSE(CameraRenderer::create(bad_rig, &why));
  EXPECT_NE(why.find("focal_px"), std::string::npos) << why;

  Scene bad_family;
  bad_family.family = "tag99h1";
  EXPECT_FALSE(CameraRenderer::create(bad_family, &why));
  EXPECT_NE(why.find("tag99h1"), std::string::npos) << why;

  Scene bad_id;
  SceneTag t;
  t.id = 100000;
  bad_id.tags = {t};
  EXPECT_FALSE(CameraRenderer::create(bad_id, &why));
  EXPECT_NE(why.find("100000"), std::string::npos) << why;
}

// ---------------------------------------------------------------- ground truth

TEST(GroundTruth, DefaultSceneCentresMatchProjection) {
  const Scene s = defaultScene();
  std::string why;
  double sum = 0.0, worst = 0.0;
  int n = 0;
  for (Eye eye : {Eye::Left, Eye::Right}) {
    cv::Mat img;
    ASSERT_TRUE(defaultRenderer().render(s.start, eye, &img, &why)) << why;
    const auto dets = detector().detect(img);
    EXPECT_EQ(dets.size(), s.tags.size());
    for (const SceneTag& t : s.tags) {
      const TagDetection* d = findDetection(dets, t.id);
      ASSERT_NE(d, nullptr) << "tag " << t.id << " not detected";
      const auto truth = projectTagCentre(s.rig, s.start, t.position, eye);
      ASSERT_TRUE(truth);
      const double err = cv::norm(d->centre - *truth);
      EXPECT_LT(err, 0.35) << "tag " << t.id << " detected " << d->centre << " true " << *truth;
      sum += err;
      worst = std::max(worst, err);
      ++n;
    }
  }
  ASSERT_EQ(n, 8);
  EXPECT_LT(sum / n, 0.15) << "worst " << worst;
}

TEST(GroundTruth, OffCentrePrincipalPointAndOtherPose) {
  // A rig whose principal point is off-centre and a pose away from the start: the projection
  // model of the renderer must follow cx, cy, f exactly.
  Scene s = defaultScene();
  s.rig.image_width = 800;
  s.rig.image_height = 600;
  s.rig.focal_px = 650.0;
  s.rig.cx = 380.0;
  s.rig.cy = 290.0;
  s.rig.baseline_m = 0.08;
  Pose2 p;
  p.r = Vec2(-1.2, 0.15);
  p.theta = -0.1;
  std::string why;
  ASSERT_TRUE(checkLayout(s, p, &why)) << why;
  auto r = CameraRenderer::create(s, &why);
  ASSERT_TRUE(r) << why;
  for (Eye eye : {Eye::Left, Eye::Right}) {
    cv::Mat img;
    ASSERT_TRUE(r->render(p, eye, &img, &why)) << why;
    ASSERT_EQ(img.cols, 800);
    ASSERT_EQ(img.rows, 600);
    const auto dets = detector().detect(img);
    for (const SceneTag& t : s.tags) {
      const TagDetection* d = findDetection(dets, t.id);
      ASSERT_NE(d, nullptr) << "tag " << t.id;
      const auto truth = projectTagCentre(s.rig, p, t.position, eye);
      EXPECT_LT(cv::norm(d->centre - *truth), 0.35) << "tag " << t.id;
    }
  }
}

TEST(GroundTruth, TriangulatedPositionsWithinThreeSigma) {
  const Scene s = defaultScene();
  std::string why;
  cv::Mat left, right;
  ASSERT_TRUE(defaultRenderer().render(s.start, Eye::Left, &left, &why)) << why;
  ASSERT_TRUE(defaultRenderer().render(s.start, Eye::Right, &right, &why)) << why;
  std::vector<int> ids;
  for (const auto& t : s.tags) ids.push_back(t.id);
  const StereoFrameResult res =
      measureStereoPair(detector(), left, right, s.rig, PixelNoise{}, s.start, &ids);
  EXPECT_TRUE(res.rejections.empty()) << res.rejections.front().detail;
  ASSERT_EQ(res.measurements.size(), s.tags.size());
  for (const TagMeasurement& m : res.measurements) {
    const Vec2 e = m.m.x_G - s.findTag(m.id)->position;
    const double mahalanobis = std::sqrt(e.dot(m.m.U_G.inverse() * e));
    EXPECT_LT(mahalanobis, 3.0) << "tag " << m.id << " error " << e.transpose();
    EXPECT_DOUBLE_EQ(m.m.u_left, m.left.centre.x);
    EXPECT_DOUBLE_EQ(m.m.x_left, quantize(m.left.centre.x) - s.rig.cx);
  }
}

TEST(GroundTruth, HiddenTagIsNotReported) {
  Scene s = defaultScene();
  // Tag 1 straight behind tag 3 as seen from the rig centre, 0.6 m farther away.
  const Vec2 dir = (s.tags[3].position - s.start.r).normalized();
  s.tags[1].position = s.tags[3].position + 0.6 * dir;
  s.tags[1].yaw = std::atan2(-dir.y(), -dir.x());
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  ASSERT_TRUE(r) << why;
  for (Eye eye : {Eye::Left, Eye::Right}) {
    cv::Mat img;
    ASSERT_TRUE(r->render(s.start, eye, &img, &why)) << why;
    const auto dets = detector().detect(img);
    EXPECT_EQ(findDetection(dets, 1), nullptr);
    EXPECT_NE(findDetection(dets, 3), nullptr);
    EXPECT_NE(findDetection(dets, 0), nullptr);
  }
}

TEST(GroundTruth, TagOutsideViewOrSeenFromBehindIsNotReported) {
  Scene s = defaultScene();
  s.tags[0].position = Vec2(-1.3, 1.2);  // 80 deg to the left of the optical axis
  s.tags[2].yaw += kPi;                  // faces away: only its plain back is visible
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  ASSERT_TRUE(r) << why;
  cv::Mat img;
  ASSERT_TRUE(r->render(s.start, Eye::Left, &img, &why)) << why;
  const auto dets = detector().detect(img);
  EXPECT_EQ(findDetection(dets, 0), nullptr);
  EXPECT_EQ(findDetection(dets, 2), nullptr);
  EXPECT_NE(findDetection(dets, 1), nullptr);
  EXPECT_NE(findDetection(dets, 3), nullptr);
}

TEST(GroundTruth, RenderedAndSimulatedPathsAgree) {
  // The simulated projection and the rendered pair end in the same code: with the projected
  // columns in place of the detected ones, associate() returns exactly measureColumns().
  const Scene s = defaultScene();
  std::vector<TagDetection> left, right;
  for (const SceneTag& t : s.tags) {
    TagDetection dl, dr;
    dl.id = dr.id = t.id;
    dl.decision_margin = dr.decision_margin = 100.0;
    dl.centre = *projectTagCentre(s.rig, s.start, t.position, Eye::Left);
    dr.centre = *projectTagCentre(s.rig, s.start, t.position, Eye::Right);
    left.push_back(dl);
    right.push_back(dr);
  }
  const auto res = associate(left, right, s.rig, PixelNoise{}, s.start, nullptr, 30.0);
  ASSERT_EQ(res.measurements.size(), 4u);
  for (const auto& m : res.measurements) {
    const Vec2 p_cam = s.start.toCamera(s.findTag(m.id)->position);
    const StereoColumns c = project(s.rig, p_cam);
    const auto direct = measureColumns(s.rig, PixelNoise{}, s.start, c.u_left, c.u_right);
    ASSERT_TRUE(direct);
    EXPECT_EQ(m.m.x_G, direct->x_G);
    EXPECT_EQ(m.m.U_G, direct->U_G);
  }
}

TEST(GroundTruth, RandomLayoutsAndStudyDistancesDetectAccurately) {
  // The study's range: random layouts put tags 0.5-2.5 m from the camera; two extra scenes put
  // one tag at each end of that range. Every tag must be found at its projected centre. The
  // sub-pixel edge fit (the default) places the centres within 0.1 px (mean under 0.03 px); the
  // library's own edges (fit_edges off) are at least 3 times farther off on average.
  std::vector<Scene> scenes;
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    RandomSceneOptions o;
    o.seed = seed;
    std::string why;
    auto s = randomScene(o, paperBaseScene(), &why);
    ASSERT_TRUE(s) << why;
    scenes.push_back(*s);
  }
  for (double dist : {0.5, 2.5}) {
    Scene s = paperBaseScene();
    SceneTag t;
    t.id = 17;
    t.position = s.start.r + Vec2(dist, 0.05);
    t.yaw = kPi;
    s.tags = {t};
    scenes.push_back(s);
  }
  DetectorOptions library_edges;
  library_edges.fit_edges = false;
  std::string why;
  const auto library = AprilTagDetector::create(library_edges, &why);
  ASSERT_TRUE(library) << why;
  double sum = 0.0, sum_library = 0.0;
  int n = 0;
  for (const Scene& s : scenes) {
    auto r = CameraRenderer::create(s, &why);
    ASSERT_TRUE(r) << why;
    for (Eye eye : {Eye::Left, Eye::Right}) {
      cv::Mat img;
      ASSERT_TRUE(r->render(s.start, eye, &img, &why)) << why;
      const auto dets = detector().detect(img);
      const auto dets_library = library->detect(img);
      EXPECT_EQ(dets.size(), s.tags.size()) << s.name;
      for (const SceneTag& t : s.tags) {
        const TagDetection* d = findDetection(dets, t.id);
        const TagDetection* dl = findDetection(dets_library, t.id);
        ASSERT_NE(d, nullptr) << s.name << " tag " << t.id;
        ASSERT_NE(dl, nullptr) << s.name << " tag " << t.id;
        const auto truth = *projectTagCentre(s.rig, s.start, t.position, eye);
        const double err = cv::norm(d->centre - truth);
        EXPECT_LT(err, 0.1) << s.name << " tag " << t.id << " at "
                            << (t.position - s.start.r).norm() << " m";
        sum += err;
        sum_library += cv::norm(dl->centre - truth);
        ++n;
      }
    }
  }
  EXPECT_LT(sum / n, 0.03);
  EXPECT_GT(sum_library, 3 * sum) << "library edges: " << sum_library / n
                                  << " px, fitted: " << sum / n << " px";
  std::printf("mean centre error over %d detections: fitted %.4f px, library edges %.4f px\n", n,
              sum / n, sum_library / n);
}

// ---------------------------------------------------------------- tag borders

namespace {

/// Mean and count of the centre errors (px, against the projected truth) of `s` rendered from
/// the start pose and four nearby poses, detected with `family` and `border_bits`; tags
/// of the scene not found count in *missed, detections of other ids in *spurious.
double borderCentreError(const Scene& s, int border_bits, int* n, int* missed, int* spurious) {
  std::string why;
  auto r = CameraRenderer::create(s, &why);
  EXPECT_TRUE(r) << why;
  DetectorOptions o;
  o.family = s.family;
  o.border_bits = border_bits;
  auto det = AprilTagDetector::create(o, &why);
  EXPECT_TRUE(det) << why;
  if (!r || !det) return NAN;
  double sum = 0.0;
  *n = *missed = *spurious = 0;
  for (const Vec2& offset :
       {Vec2(0, 0), Vec2(0.3, 0.1), Vec2(0.5, -0.2), Vec2(-0.2, 0.25), Vec2(0.7, 0.3)}) {
    const Pose2 pose{s.start.r + offset, s.start.theta - 0.2 * offset.y()};
    for (Eye eye : {Eye::Left, Eye::Right}) {
      cv::Mat img;
      EXPECT_TRUE(r->render(pose, eye, &img, &why)) << why;
      const auto dets = det->detect(img);
      for (const TagDetection& d : dets)
        if (!s.findTag(d.id)) ++*spurious;
      for (const SceneTag& t : s.tags) {
        const auto truth = projectTagCentre(s.rig, pose, t.position, eye);
        if (!truth || !checkLayout(s, pose, nullptr)) continue;
        const TagDetection* d = findDetection(dets, t.id);
        if (!d) {
          ++*missed;
          continue;
        }
        sum += cv::norm(d->centre - *truth);
        ++*n;
      }
    }
  }
  return *n > 0 ? sum / *n : NAN;
}

}  // namespace

// Kalibr's 2-bit tags, rendered and detected with the 2-bit variant, are found at their true
// centres as accurately as the stock 1-bit tags (at most 0.10 px mean); the stock family finds
// nothing on them.
TEST(GroundTruth, TwoBitBorderTagsAreDetectedAsAccuratelyAsStockOnes) {
  Scene one = defaultScene();
  Scene two = one;
  two.border_bits = 2;
  int n1 = 0, m1 = 0, s1 = 0, n2 = 0, m2 = 0, s2 = 0;
  const double e1 = borderCentreError(one, 1, &n1, &m1, &s1);
  const double e2 = borderCentreError(two, 2, &n2, &m2, &s2);
  EXPECT_GE(n1, 20);
  EXPECT_EQ(n2, n1);
  EXPECT_EQ(m1 + m2 + s1 + s2, 0);
  EXPECT_LT(e1, 0.15) << "1-bit mean centre error";  // as GroundTruth.DefaultScene...
  EXPECT_LE(e2, 0.10) << "2-bit mean centre error (1-bit: " << e1 << ")";
  EXPECT_LE(e2, e1 + 0.02) << "2-bit tags less accurate than stock ones";
  std::printf("mean centre error over %d detections: 1-bit %.4f px, 2-bit %.4f px\n", n1, e1, e2);
  int n = 0, missed = 0, spurious = 0;
  borderCentreError(two, 1, &n, &missed, &spurious);
  EXPECT_EQ(n, 0) << "the stock family decodes 2-bit tags";
}

TEST(Renderer, BorderBitsAreCheckedWithTheFamily) {
  Scene s = defaultScene();
  s.border_bits = 2;
  s.family = "tagStandard41h12";
  std::string why;
  EXPECT_FALSE(CameraRenderer::create(s, &why));
  EXPECT_NE(why.find("tagStandard41h12"), std::string::npos) << why;
  s.family = "tag36h11";
  s.border_bits = 3;
  EXPECT_FALSE(CameraRenderer::create(s, &why));
  EXPECT_NE(why.find("3"), std::string::npos) << why;
}

TEST(SceneFile, BorderBitsRoundTripAndBadValues) {
  Scene s = defaultScene();
  s.border_bits = 2;
  const std::string path = tempPath("border.yaml");
  std::string why;
  ASSERT_TRUE(saveScene(path, s, &why)) << why;
  const auto back = loadScene(path, &why);
  ASSERT_TRUE(back) << why;
  EXPECT_EQ(back->border_bits, 2);
  std::ifstream in(path);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("border_bits: 2");
  ASSERT_NE(at, std::string::npos) << text;
  for (const char* bad : {"border_bits: 0", "border_bits: 1.5", "border_bits: 3"}) {
    std::string t = text;
    t.replace(at, std::string("border_bits: 2").size(), bad);
    writeFile(path, t);
    EXPECT_FALSE(loadScene(path, &why)) << bad;
    EXPECT_NE(why.find("border_bits"), std::string::npos) << why;
  }
  std::filesystem::remove(path);
}
