// A rig file's `calibration_sd` (lib/CONVENTIONS.md, "Rig files"): written and read back exactly,
// absent when not given, and bad values refused with the file and the key named.
#include <gtest/gtest.h>

#include "nbv/io/rig_file.hpp"
#include "nbv_test/temp_dir.hpp"

using namespace nbv;
using nbv::test::TempDir;
using nbv::test::writeText;

TEST(RigCalibrationSd, RoundTrips) {
  TempDir tmp("nbv_rig_sd");
  RigFile rf;
  CalibrationUncertainty c;
  c.baseline_rel = 0.0012;
  c.focal_rel = 0.0007;
  c.principal_point_px = 0.31;
  c.vertical_misalignment_px = 0.08;
  c.horizontal_misalignment_px = 0.11;
  c.residual_distortion_px = 0.25;
  rf.calibration_sd = c;
  std::string why;
  ASSERT_TRUE(saveRigFile(tmp / "rig.yaml", rf, &why)) << why;
  const auto back = loadRigFile(tmp / "rig.yaml", &why);
  ASSERT_TRUE(back.has_value()) << why;
  ASSERT_TRUE(back->calibration_sd.has_value());
  const CalibrationUncertainty& b = *back->calibration_sd;
  EXPECT_EQ(b.baseline_rel, c.baseline_rel);
  EXPECT_EQ(b.focal_rel, c.focal_rel);
  EXPECT_EQ(b.principal_point_px, c.principal_point_px);
  EXPECT_EQ(b.vertical_misalignment_px, c.vertical_misalignment_px);
  EXPECT_EQ(b.horizontal_misalignment_px, c.horizontal_misalignment_px);
  EXPECT_EQ(b.residual_distortion_px, c.residual_distortion_px);
  // Without one the file has none (and the writer writes none).
  ASSERT_TRUE(saveRigFile(tmp / "plain.yaml", RigFile{}, &why)) << why;
  const auto plain = loadRigFile(tmp / "plain.yaml", &why);
  ASSERT_TRUE(plain.has_value()) << why;
  EXPECT_FALSE(plain->calibration_sd.has_value());
}

TEST(RigCalibrationSd, BadValuesNameTheFileAndTheKey) {
  TempDir tmp("nbv_rig_sd_bad");
  const std::string head =
      "%YAML:1.0\n---\nimage_width: 1024\nimage_height: 768\nfocal_px: 731.2\ncx: 512\n"
      "cy: 384\nbaseline_m: 0.05\n";
  const std::string full =
      "calibration_sd:\n  baseline_rel: 0.001\n  focal_rel: 0.001\n  principal_point_px: 0.3\n"
      "  vertical_misalignment_px: 0.1\n  horizontal_misalignment_px: 0.1\n";
  struct Case {
    std::string body, key;
  } cases[] = {
      {full + "  residual_distortion_px: -0.2\n", "calibration_sd.residual_distortion_px"},
      {full, "calibration_sd.residual_distortion_px"},  // missing
      {full + "  residual_distortion_px: 0.2\n  colour: 3\n", "calibration_sd.colour"},
      {"calibration_sd: 3\n", "calibration_sd"},
      {full + "  residual_distortion_px: .nan\n", "calibration_sd.residual_distortion_px"}};
  for (const Case& c : cases) {
    const std::string path = tmp / "rig.yaml";
    writeText(path, head + c.body);
    std::string why;
    EXPECT_FALSE(loadRigFile(path, &why).has_value()) << c.body;
    EXPECT_NE(why.find(path), std::string::npos) << why;
    EXPECT_NE(why.find(c.key), std::string::npos) << why;
  }
}
