// `nbv replay` of an EuRoC/ASL sequence that carries its calibration as mav0/cam{0,1}/sensor.yaml
// (no rig.yaml, no --rig), and the recorded clock in its outputs (timestamp_ns).
#include <cstdio>

#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv_test/asl_copy.hpp"
#include "nbv_test/data.hpp"
#include "pipeline/replay_fixture.hpp"

namespace nbv::replay_test {
namespace {

[[maybe_unused]] auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ReplayCleanup);

constexpr int kFrames = 4;

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// A sensor.yaml for camera `cam` of a rectified rig: K from (f, cx, cy) in OpenCV's pixel
// convention, no distortion, the camera at body x = cam * b with the body's axes.
std::string sensorYaml(const StereoRig& rig, int cam) {
  const double tx = cam == 0 ? 0.0 : rig.baseline_m;
  return "sensor_type: camera\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1.0, 0.0, 0.0, " + num(tx) +
         ", 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0]\nrate_hz: 20\n"
         "resolution: [" +
         std::to_string(rig.image_width) + ", " + std::to_string(rig.image_height) +
         "]\ncamera_model: pinhole\nintrinsics: [" + num(rig.focal_px) + ", " + num(rig.focal_px) +
         ", " + num(rig.cx - 0.5) + ", " + num(rig.cy - 0.5) +
         "]\ndistortion_model: radial-tangential\ndistortion_coefficients: [0.0, 0.0, 0.0, 0.0]\n";
}

TEST(ReplayFormats, AslSequenceWithSensorYamlReplaysWithoutRigAndLogsTheClock) {
  TempDir scratch;
  const fs::path rec = scratch.path() / "rec", live = scratch.path() / "live";
  const std::string scene = nbv::test::defaultScenePath();
  CommandResult c = runNbv({"run", "--scene", scene, "--steps", std::to_string(kFrames),
                            "--step-mm", "2", "--out", live.string(), "--record", rec.string()},
                           scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const fs::path asl = scratch.path() / "asl";
  std::string why;
  test::AslCopyOptions clock;
  ASSERT_TRUE(test::writeAslCopy(rec.string(), asl.string(), &why, clock)) << why;
  const auto recorded = loadRigFile((rec / "rig.yaml").string(), &why);
  ASSERT_TRUE(recorded) << why;
  fs::remove(asl / "rig.yaml");
  writeText((asl / "mav0/cam0/sensor.yaml").string(), sensorYaml(recorded->rig, 0));
  writeText((asl / "mav0/cam1/sensor.yaml").string(), sensorYaml(recorded->rig, 1));

  const std::string out = scratch / "out";
  c = runNbv({"replay", asl.string(), "--out", out, "--step-mm", "2", "--dump-frames", "2"},
             scratch.path());
  ASSERT_EQ(c.exit_code, 0) << c.command << "\n" << c.err;
  const auto s = readJson(out + "/summary.json");
  EXPECT_EQ(s["layout"], "asl");
  EXPECT_EQ(s["frames"], kFrames);
  EXPECT_EQ(s["rectified"], true);
  EXPECT_NEAR(s["rig"]["baseline_m"].get<double>(), recorded->rig.baseline_m, 1e-9);
  EXPECT_EQ(s["rig"]["format"], "EuRoC sensor.yaml pair");
  EXPECT_EQ(s["rig"]["files"].size(), 2u);
  EXPECT_TRUE(s["rig"]["warnings"].empty());
  EXPECT_NEAR(s["rig"]["focal_px"].get<double>(), recorded->rig.focal_px,
              1e-6 * recorded->rig.focal_px);
  // The same targets as the live run, to well under a millimetre (the rectification of an ideal
  // pair is the identity up to interpolation).
  const auto ls = readJson((live / "summary.json").string());
  ASSERT_FALSE(ls["targets"].empty());
  for (const auto& [id, t] : ls["targets"].items()) {
    ASSERT_TRUE(s["targets"].contains(id)) << "target " << id;
    for (int k = 0; k < 2; ++k)
      EXPECT_NEAR(t["estimate"][k].get<double>(), s["targets"][id]["estimate"][k].get<double>(),
                  1e-4)
          << "target " << id;
  }
  // timestamp_ns: data.csv's nanoseconds, the last column of both logs.
  const Table obs = readTable(out + "/observations.csv");
  ASSERT_FALSE(obs.rows.empty());
  EXPECT_EQ(obs.header.back(), "timestamp_ns");
  EXPECT_EQ(obs.header.size(), 17u);
  for (std::size_t i = 0; i < obs.rows.size(); ++i)
    EXPECT_EQ(std::stoll(obs.text(i, "timestamp_ns")),
              clock.start_ns + std::stoll(obs.text(i, "frame")) * clock.period_ns);
  const Table tr = readTable(out + "/trajectory.csv");
  ASSERT_EQ(tr.rows.size(), static_cast<std::size_t>(kFrames));
  EXPECT_EQ(tr.header.back(), "timestamp_ns");
  for (std::size_t i = 0; i < tr.rows.size(); ++i)
    EXPECT_EQ(std::stoll(tr.text(i, "timestamp_ns")),
              clock.start_ns + std::stoll(tr.text(i, "frame")) * clock.period_ns);
  // Annotated frames are named by frame and timestamp.
  EXPECT_TRUE(fs::exists(out + "/frames/000000_" + std::to_string(clock.start_ns) + ".png"));
  EXPECT_TRUE(fs::exists(out + "/frames/000002_" +
                         std::to_string(clock.start_ns + 2 * clock.period_ns) + ".png"));
}

}  // namespace
}  // namespace nbv::replay_test
