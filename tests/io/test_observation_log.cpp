#include <gtest/gtest.h>

#include <random>

#include "io_test_util.hpp"
#include "nbv/filter/target_estimate.hpp"
#include "nbv/io/observation_log.hpp"

using namespace nbv;
using nbv::test::readText;
using nbv::test::TempDir;
using nbv::test::writeText;

namespace {

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// A short simulated run: the camera circles a cluster of targets; each frame every target in view
// is measured (projected, quantized, triangulated: eq. 1, 2, 7) and fused (eq. 3-6).
struct SimulatedRun {
  StereoRig rig;
  PixelNoise noise;
  std::vector<std::pair<int, Vec2>> targets{
      {3, Vec2(0.2, 0.1)}, {5, Vec2(-0.3, 0.4)}, {9, Vec2(0.05, -0.35)}};
  std::vector<ObservationRow> rows;

  explicit SimulatedRun(int frames) {
    TargetMap map;
    std::mt19937_64 gen(11);
    std::normal_distribution<double> pixel(0.0, 0.25);
    for (int k = 0; k < frames; ++k) {
      Pose2 cam;
      const double a = kPi + 0.02 * k;
      cam.r = Vec2(1.5 * std::cos(a), 1.5 * std::sin(a));
      cam.theta = wrapAngle(a + kPi);  // facing the cluster centre
      for (const auto& [id, x] : targets) {
        const Vec2 p = cam.toCamera(x);
        if (!inCommonView(rig, p)) continue;
        const StereoColumns c = project(rig, p);
        const auto m =
            measureColumns(rig, noise, cam, c.u_left + pixel(gen), c.u_right + pixel(gen));
        if (!m) continue;
        const TargetEstimate& e = map.update(id, m->x_G, m->U_G);
        rows.push_back(makeObservationRow(k, cam, id, *m, e, x));
      }
    }
  }
};

}  // namespace

TEST(ObservationLog, HeaderIsTheDesignContract) {
  TempDir dir;
  std::string why;
  auto w = ObservationLogWriter::create(dir / "observations.csv", &why);
  ASSERT_TRUE(w) << why;
  ASSERT_TRUE(w->endFrame(&why)) << why;
  EXPECT_EQ(readText(dir / "observations.csv"),
            "frame,cam_x,cam_y,cam_theta,tag_id,u_left,u_right,x_left,x_right,est_x,est_y,cov_xx,"
            "cov_xy,cov_yy,true_x,true_y\n");
  const auto rows = readObservationLog(dir / "observations.csv", &why);
  ASSERT_TRUE(rows) << why;
  EXPECT_TRUE(rows->empty());
}

TEST(ObservationLog, TimestampColumnIsAppendedLast) {
  TempDir dir;
  const SimulatedRun run(5);
  ASSERT_GE(run.rows.size(), 2u);
  std::vector<ObservationRow> rows(run.rows.begin(), run.rows.begin() + 2);
  rows[0].timestamp_ns = 1403636579763555584;  // a EuRoC clock value
  rows[1].timestamp_ns.reset();                // a frame without a clock: empty
  std::string why;
  {
    auto w = ObservationLogWriter::create(dir / "obs.csv", &why, true);
    ASSERT_TRUE(w) << why;
    ASSERT_TRUE(w->writeFrame(rows, &why)) << why;
  }
  const std::string text = readText(dir / "obs.csv");
  EXPECT_EQ(text.substr(0, text.find('\n')), std::string(kObservationLogHeader) + ",timestamp_ns");
  const size_t second = text.find('\n') + 1;
  const std::string first_row = text.substr(second, text.find('\n', second) - second);
  EXPECT_EQ(first_row.substr(first_row.rfind(',') + 1), "1403636579763555584");
  const auto back = readObservationLog(dir / "obs.csv", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->size(), 2u);
  EXPECT_EQ((*back)[0].timestamp_ns, rows[0].timestamp_ns);
  EXPECT_FALSE((*back)[1].timestamp_ns);
  EXPECT_EQ((*back)[0].estimate, rows[0].estimate);
  // A row of the wrong width names the header's count.
  writeText(dir / "short.csv", std::string(kObservationLogHeader) +
                                   ",timestamp_ns\n0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,"
                                   "1e-6,0,2e-6,,\n");
  EXPECT_FALSE(readObservationLog(dir / "short.csv", &why));
  EXPECT_EQ(why, dir / "short.csv" + ":2: expected 17 fields, got 16");
  writeText(dir / "bad.csv", std::string(kObservationLogHeader) +
                                 ",timestamp_ns\n0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,"
                                 "1e-6,0,2e-6,,,12.5\n");
  EXPECT_FALSE(readObservationLog(dir / "bad.csv", &why));
  EXPECT_NE(why.find("column 17 ('timestamp_ns')"), std::string::npos) << why;
}

TEST(ObservationLog, RowsRoundTripBitForBit) {
  TempDir dir;
  const SimulatedRun run(40);
  ASSERT_GT(run.rows.size(), 60u);
  std::vector<ObservationRow> rows = run.rows;
  rows[1].truth.reset();  // unknown ground truth is written as empty fields
  std::string why;
  {
    auto w = ObservationLogWriter::create(dir / "obs.csv", &why);
    ASSERT_TRUE(w) << why;
    for (const auto& r : rows) ASSERT_TRUE(w->append(r, &why)) << why;
    ASSERT_TRUE(w->endFrame(&why)) << why;
    EXPECT_EQ(w->rowsWritten(), rows.size());
  }
  const auto back = readObservationLog(dir / "obs.csv", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->size(), rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const ObservationRow &a = rows[i], &b = (*back)[i];
    EXPECT_EQ(b.line, static_cast<int>(i) + 2);
    EXPECT_EQ(a.frame, b.frame);
    EXPECT_EQ(a.tag_id, b.tag_id);
    EXPECT_EQ(a.camera.r, b.camera.r);
    EXPECT_EQ(a.camera.theta, b.camera.theta);
    EXPECT_EQ(a.u_left, b.u_left);
    EXPECT_EQ(a.u_right, b.u_right);
    EXPECT_EQ(a.x_left, b.x_left);
    EXPECT_EQ(a.x_right, b.x_right);
    ASSERT_EQ(a.estimate.has_value(), b.estimate.has_value());
    ASSERT_EQ(a.covariance.has_value(), b.covariance.has_value());
    if (a.estimate) {
      EXPECT_EQ(*a.estimate, *b.estimate);
      EXPECT_EQ((*a.covariance)(0, 0), (*b.covariance)(0, 0));
      EXPECT_EQ((*a.covariance)(0, 1), (*b.covariance)(0, 1));
      EXPECT_EQ((*a.covariance)(1, 1), (*b.covariance)(1, 1));
      EXPECT_EQ((*b.covariance)(1, 0), (*b.covariance)(0, 1));
    }
    ASSERT_EQ(a.truth.has_value(), b.truth.has_value());
    if (a.truth) {
      EXPECT_EQ(*a.truth, *b.truth);
    }
  }
  EXPECT_TRUE(contains(readText(dir / "obs.csv"), "\n0,")) << "frame column first";
}

TEST(ObservationLog, RefusingTheLoggedPixelsReproducesTheEstimates) {
  // Only x_left, x_right and the camera pose are needed to redo eq. (1), (2), (7) and (3)-(6):
  // the fused estimates in the file must follow.
  TempDir dir;
  const SimulatedRun run(60);
  std::string why;
  {
    auto w = ObservationLogWriter::create(dir / "obs.csv", &why);
    ASSERT_TRUE(w) << why;
    ASSERT_TRUE(w->writeFrame(run.rows, &why)) << why;
  }
  const auto rows = readObservationLog(dir / "obs.csv", &why);
  ASSERT_TRUE(rows) << why;
  TargetMap map;
  for (const auto& r : *rows) {
    Mat2 J;
    const auto p = triangulate(run.rig, r.x_left, r.x_right, &J, &why);
    ASSERT_TRUE(p) << why;
    const Mat2 R = r.camera.R_CtoG();
    const TargetEstimate& e = map.update(r.tag_id, R * *p + r.camera.r,
                                         R * cameraCovariance(J, run.noise) * R.transpose());
    ASSERT_TRUE(r.estimate && r.covariance) << "line " << r.line;
    EXPECT_NEAR((e.mean - *r.estimate).norm(), 0.0, 1e-12) << "line " << r.line;
    EXPECT_NEAR((e.cov - *r.covariance).norm(), 0.0, 1e-12 * r.covariance->norm())
        << "line " << r.line;
    // x_* are the quantized u_* of eq. (1).
    EXPECT_EQ(r.x_left, quantize(r.u_left) - run.rig.cx);
    EXPECT_EQ(r.x_right, quantize(r.u_right) - run.rig.cx);
  }
  EXPECT_EQ(map.size(), run.targets.size());
}

TEST(ObservationLog, EachFrameIsOnDiskWhenEndFrameReturns) {
  TempDir dir;
  const SimulatedRun run(3);
  std::string why;
  auto w = ObservationLogWriter::create(dir / "obs.csv", &why);
  ASSERT_TRUE(w) << why;
  std::vector<ObservationRow> frame0;
  for (const auto& r : run.rows)
    if (r.frame == 0) frame0.push_back(r);
  ASSERT_FALSE(frame0.empty());
  ASSERT_TRUE(w->writeFrame(frame0, &why)) << why;
  const auto rows = readObservationLog(dir / "obs.csv", &why);  // writer still open
  ASSERT_TRUE(rows) << why;
  EXPECT_EQ(rows->size(), frame0.size());
}

TEST(ObservationLog, WriterRefusesNonFiniteValues) {
  TempDir dir;
  std::string why;
  auto w = ObservationLogWriter::create(dir / "obs.csv", &why);
  ASSERT_TRUE(w) << why;
  ObservationRow r;
  r.frame = 4;
  r.tag_id = 2;
  r.estimate = Vec2(std::nan(""), 0.0);
  r.covariance = Mat2::Identity();
  EXPECT_FALSE(w->append(r, &why));
  EXPECT_EQ(why, dir / "obs.csv" + ": frame 4, tag 2: refusing to log a non-finite value");
  EXPECT_EQ(w->rowsWritten(), 0u);
}

TEST(ObservationLogBadInput, WrongHeader) {
  TempDir dir;
  writeText(dir / "obs.csv", "frame,cam_x\n1,2\n");
  std::string why;
  EXPECT_FALSE(readObservationLog(dir / "obs.csv", &why));
  EXPECT_EQ(why, dir / "obs.csv" + ":1: expected the header " + kObservationLogHeader +
                     " (optionally followed by ,timestamp_ns)");
  writeText(dir / "empty.csv", "");
  EXPECT_FALSE(readObservationLog(dir / "empty.csv", &why));
  EXPECT_TRUE(contains(why, dir / "empty.csv" + ": empty file")) << why;
  EXPECT_FALSE(readObservationLog(dir / "missing.csv", &why));
  EXPECT_EQ(why, dir / "missing.csv" + ": cannot open");
}

TEST(ObservationLogBadInput, RowsWithWrongFieldsNameLineAndColumn) {
  TempDir dir;
  const std::string header = std::string(kObservationLogHeader) + "\n";
  const std::string good = "0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,1e-6,0,2e-6,,\n";
  std::string why;

  writeText(dir / "a.csv", header + good + "0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,1e-6,0\n");
  EXPECT_FALSE(readObservationLog(dir / "a.csv", &why));
  EXPECT_EQ(why, dir / "a.csv" + ":3: expected 16 fields, got 13");

  writeText(dir / "b.csv",
            header + good + "0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,NaN,0.2,1e-6,0,2e-6,,\n");
  EXPECT_FALSE(readObservationLog(dir / "b.csv", &why));
  EXPECT_EQ(why, dir / "b.csv" + ":3: column 10 ('est_x'): 'NaN' is not a finite number");

  writeText(dir / "c.csv",
            header + "0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,1e-6,0,2e-6,1.0,\n");
  EXPECT_FALSE(readObservationLog(dir / "c.csv", &why));
  EXPECT_EQ(why, dir / "c.csv" + ":2: true_x and true_y must both be empty or both be numbers");

  writeText(dir / "d.csv", header + "x,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,1e-6,0,2e-6,,\n");
  EXPECT_FALSE(readObservationLog(dir / "d.csv", &why));
  EXPECT_EQ(why, dir / "d.csv" + ":2: column 1 ('frame'): 'x' is not an integer");

  writeText(dir / "e.csv", header + good);
  const auto ok = readObservationLog(dir / "e.csv", &why);
  ASSERT_TRUE(ok) << why;
  ASSERT_EQ(ok->size(), 1u);
  EXPECT_FALSE((*ok)[0].truth);
  EXPECT_EQ((*ok)[0].u_right, 480.7);
}

// Issue 21, "no silent garbage": a tag the fusion has not estimated yet (every observation of it
// rejected so far: updates == 0) was logged as est 0,0 and covariance 0,0,0, as if that were a
// result. It is now five empty fields, read back as "no estimate", never as zeros.
TEST(ObservationLog, NoEstimateIsWrittenAsEmptyFieldsNotZeros) {
  TempDir dir;
  const SimulatedRun run(2);
  ASSERT_FALSE(run.rows.empty());
  StereoMeasurement m;
  m.u_left = 500.25;
  m.u_right = 480.75;
  m.x_left = -11.5;
  m.x_right = -31.5;
  const TargetEstimate unseen;  // what a fusion returns for a target it has no estimate of
  ASSERT_EQ(unseen.updates, 0);
  const ObservationRow none = makeObservationRow(1, Pose2{}, 7, m, unseen, Vec2(0.5, 1.5));
  EXPECT_FALSE(none.estimate);
  EXPECT_FALSE(none.covariance);
  std::string why;
  {
    auto w = ObservationLogWriter::create(dir / "obs.csv", &why);
    ASSERT_TRUE(w) << why;
    ASSERT_TRUE(w->writeFrame({run.rows[0], none}, &why)) << why;
  }
  const std::string text = readText(dir / "obs.csv");
  EXPECT_TRUE(contains(text, "\n1,0,0,0,7,500.25,480.75,-11.5,-31.5,,,,,,0.5,1.5\n")) << text;
  const auto back = readObservationLog(dir / "obs.csv", &why);
  ASSERT_TRUE(back) << why;
  ASSERT_EQ(back->size(), 2u);
  EXPECT_TRUE((*back)[0].estimate && (*back)[0].covariance);
  EXPECT_FALSE((*back)[1].estimate);
  EXPECT_FALSE((*back)[1].covariance);
  EXPECT_EQ((*back)[1].u_left, 500.25);
  ASSERT_TRUE((*back)[1].truth);

  // Half an estimate is neither: refused by the writer and by the reader.
  ObservationRow half = none;
  half.estimate = Vec2(0.1, 0.2);
  auto w = ObservationLogWriter::create(dir / "half.csv", &why);
  ASSERT_TRUE(w) << why;
  EXPECT_FALSE(w->append(half, &why));
  EXPECT_TRUE(contains(why, "an estimate without its covariance")) << why;
  const std::string header = std::string(kObservationLogHeader) + "\n";
  writeText(dir / "partial.csv", header + "0,1,2,0.5,3,500.2,480.7,-11.5,-31.5,0.1,0.2,,,,,\n");
  EXPECT_FALSE(readObservationLog(dir / "partial.csv", &why));
  EXPECT_EQ(why, dir / "partial.csv" +
                     ":2: est_x, est_y, cov_xx, cov_xy and cov_yy must all be empty (no "
                     "estimate) or all be numbers");
}
