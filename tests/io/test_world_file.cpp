// World files (lib/CONVENTIONS.md, "World files"): round trip, presets as a base, and the refusal
// of bad files with the file and the key named.
#include <gtest/gtest.h>

#include "nbv/io/world_file.hpp"
#include "nbv_test/temp_dir.hpp"

using namespace nbv;
using nbv::test::TempDir;
using nbv::test::writeText;

namespace {

void expectSame(const World& a, const World& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(worldJson(a), worldJson(b));
}

/// loadWorld fails on `text` with a message holding the file's path and `expected`.
void expectRefused(const TempDir& tmp, const std::string& text, const std::string& expected) {
  const std::string path = tmp / "bad.yaml";
  writeText(path, text);
  std::string why;
  EXPECT_FALSE(loadWorld(path, &why).has_value()) << text;
  EXPECT_NE(why.find(path), std::string::npos) << why;
  EXPECT_NE(why.find(expected), std::string::npos) << why;
}

const char* kFull = R"(name: mine
seed: 12
calibration:
  baseline_rel_sd: 0.002
  focal_rel_sd: 0.001
  principal_point_sd_px: 0.3
  vertical_misalignment_sd_px: 0.1
  horizontal_misalignment_sd_px: 0.05
  residual_distortion_sd_px: 0.2
odometry:
  translation_rel_sd: 0.01
  heading_sd_deg_per_m: 0.5
  turn_rel_sd: 0.01
  scale_drift_sd: 0.01
  heading_drift_sd_deg_per_m: 0.5
sensor:
  exposure_gain: 1.2
  shot_noise_dn2_per_dn: 0.02
  read_noise_sd_dn: 0.3
  defocus_sigma_px: 0.6
)";

}  // namespace

TEST(WorldFile, RoundTripOfThePresetsAndAFullFile) {
  TempDir tmp;
  std::string why;
  for (const World& w : {World::ideal(), World::realistic()}) {
    const std::string path = tmp / (w.name + ".yaml");
    ASSERT_TRUE(saveWorld(path, w, &why)) << why;
    const auto back = loadWorld(path, &why);
    ASSERT_TRUE(back.has_value()) << why;
    expectSame(*back, w);
    EXPECT_EQ(back->isIdeal(), w.isIdeal());
  }
  writeText(tmp / "full.yaml", kFull);
  const auto full = loadWorld(tmp / "full.yaml", &why);
  ASSERT_TRUE(full.has_value()) << why;
  EXPECT_EQ(full->name, "mine");
  EXPECT_EQ(full->seed, 12u);
  EXPECT_EQ(full->calibration.baseline_rel_sd, 0.002);
  EXPECT_EQ(full->calibration.horizontal_misalignment_sd_px, 0.05);
  EXPECT_EQ(full->sensor.exposure_gain, 1.2);
  ASSERT_TRUE(saveWorld(tmp / "again.yaml", *full, &why)) << why;
  expectSame(*loadWorld(tmp / "again.yaml", &why), *full);
  // A seed beyond int is written as a double, exact up to 2^53.
  World big = World::realistic();
  big.seed = (1ull << 53) - 12345;
  ASSERT_TRUE(saveWorld(tmp / "big.yaml", big, &why)) << why;
  const auto big_back = loadWorld(tmp / "big.yaml", &why);
  ASSERT_TRUE(big_back.has_value()) << why;
  EXPECT_EQ(big_back->seed, big.seed);
}

TEST(WorldFile, ABaseFillsTheKeysLeftOut) {
  TempDir tmp;
  writeText(tmp / "w.yaml", "name: noisy only\nbase: ideal\nsensor:\n  read_noise_sd_dn: 2\n");
  std::string why;
  const auto w = loadWorld(tmp / "w.yaml", &why);
  ASSERT_TRUE(w.has_value()) << why;
  EXPECT_EQ(w->name, "noisy only");
  EXPECT_EQ(w->sensor.read_noise_sd_dn, 2.0);
  EXPECT_TRUE(w->calibrationIdeal());
  EXPECT_TRUE(w->odometryIdeal());
  EXPECT_EQ(w->seed, 0u);
  writeText(tmp / "r.yaml", "name: r2\nbase: realistic\nseed: 9\n");
  const auto r = loadWorld(tmp / "r.yaml", &why);
  ASSERT_TRUE(r.has_value()) << why;
  EXPECT_EQ(r->seed, 9u);
  EXPECT_EQ(worldJson(*r)["calibration"], worldJson(World::realistic())["calibration"]);
}

TEST(WorldFile, BadFilesAreRefusedNamingTheKey) {
  TempDir tmp;
  std::string full = kFull;
  auto without = [&](const std::string& line) {
    std::string t = full;
    t.erase(t.find(line), line.size());
    return t;
  };
  auto replaced = [&](const std::string& from, const std::string& to) {
    std::string t = full;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  expectRefused(tmp, without("  focal_rel_sd: 0.001\n"), "calibration.focal_rel_sd");
  expectRefused(tmp, without("seed: 12\n"), "seed");
  expectRefused(tmp, without("name: mine\n"), "name");
  expectRefused(tmp, replaced("read_noise_sd_dn: 0.3", "read_noise_sd_dn: -0.3"),
                "sensor.read_noise_sd_dn");
  expectRefused(tmp, replaced("turn_rel_sd: 0.01", "turn_rel_sd: lots"), "odometry.turn_rel_sd");
  expectRefused(tmp, replaced("turn_rel_sd: 0.01", "turn_sd: 0.01"), "odometry.turn_sd");
  expectRefused(tmp, replaced("seed: 12", "seed: 1.5"), "seed");
  expectRefused(tmp, replaced("seed: 12", "seed: -1"), "seed");
  expectRefused(tmp, full + "colour: blue\n", "unknown key colour");
  expectRefused(tmp, "name: x\nbase: perfect\n", "unknown preset perfect");
  expectRefused(tmp, "name: x\ncalibration: 3\nodometry: {}\nsensor: {}\nseed: 1\n",
                "calibration must be a map");
  expectRefused(tmp, "name: x\nseed: 1\n", "missing map calibration");
  expectRefused(tmp, "- a list\n", "");
  std::string why;
  EXPECT_FALSE(loadWorld(tmp / "absent.yaml", &why).has_value());
  EXPECT_NE(why.find("cannot be read"), std::string::npos) << why;
}

TEST(WorldFile, ResolveTakesAPresetOrAFile) {
  TempDir tmp;
  std::string why;
  EXPECT_TRUE(resolveWorld("ideal", &why)->isIdeal());
  EXPECT_EQ(resolveWorld("realistic", &why)->name, "realistic");
  writeText(tmp / "w.yaml", "name: w\nbase: realistic\n");
  EXPECT_EQ(resolveWorld(tmp / "w.yaml", &why)->name, "w");
  EXPECT_FALSE(resolveWorld("realistik", &why).has_value());
  EXPECT_NE(why.find("realistik"), std::string::npos) << why;
  EXPECT_NE(why.find("ideal, realistic"), std::string::npos) << why;
}

TEST(WorldFile, JsonOfADraw) {
  const WorldRealization r = realizeWorld(World::realistic(), StereoRig{}, 3);
  const nlohmann::json j = realizationJson(r);
  EXPECT_EQ(j["true_rig"]["baseline_m"], r.truth.baseline_m);
  EXPECT_EQ(j["believed_rig"]["focal_px"], StereoRig{}.focal_px);
  EXPECT_NEAR(j["true_rig"]["vertical_misalignment_px"].get<double>(),
              r.rig.right_pitch_rad * r.truth.focal_px, 1e-12);
  EXPECT_EQ(worldJson(World::realistic())["sensor"]["defocus_sigma_px"], 0.6);
}
