// nbv rig: reads a stereo calibration in any supported format, prints what nbv understood and
// writes nbv's rig file (the rectified rig and the full model).
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "nbv/io/foreign_rig.hpp"
#include "nbv/io/kalibr_results.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/yaml_reader.hpp"
#include "stream_input.hpp"

namespace nbv::app {
namespace {

struct RigCmdArgs {
  std::string file, file2, out, size, cams, kalibr_results;
  double baseline_units = 0.0, square = 0.0, fov = 0.0;
};

// "WxH" -> size; false when malformed.
bool parseSize(const std::string& text, cv::Size* out) {
  int w = 0, h = 0;
  char x = 0, rest = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> rest)) return false;
  *out = cv::Size(w, h);
  return true;
}

// "I,J" -> {I, J}; false when malformed.
bool parseCams(const std::string& text, std::vector<int>* out) {
  int i = -1, j = -1;
  char comma = 0, rest = 0;
  std::istringstream in(text);
  if (!(in >> i >> comma >> j) || comma != ',' || (in >> rest) || i < 0 || j < 0 || i > 999 ||
      j > 999 || i == j)
    return false;
  *out = {i, j};
  return true;
}

const std::vector<std::pair<std::string, std::string>> kRigOptionNames{
    {kRigNeedsSquareSize, "--square"},  {kRigNeedsUnit, "--baseline-units"},
    {kRigNeedsImageSize, "--size WxH"}, {kRigNeedsBothFiles, "nbv rig FILE1 FILE2"},
    {kRigNeedsCams, "--cams I,J"},      {kRigNeedsFov, "--fov DEG"}};

int runRig(const RigCmdArgs& a) {
  RigReadOptions o;
  o.baseline_units_m = a.baseline_units;
  o.square_m = a.square;
  o.fisheye_fov_deg = a.fov;
  if (!a.cams.empty() && !parseCams(a.cams, &o.cams))
    return fail(
        "rig", "--cams: expected two different camera numbers I,J (e.g. 2,3), got '" + a.cams + "'",
        2);
  const auto size_used = std::make_shared<bool>(false);
  if (!a.size.empty()) {
    cv::Size size;
    if (!parseSize(a.size, &size))
      return fail("rig", "--size: expected WxH in pixels (e.g. 1280x720), got '" + a.size + "'", 2);
    // The range every rig reader applies, checked here so that the option is named, not a file.
    if (size.width < kMinImageSide || size.height < kMinImageSide || size.width > kMaxImageSide ||
        size.height > kMaxImageSide)
      return fail("rig",
                  "--size " + a.size + ": each side must be in [" + std::to_string(kMinImageSide) +
                      ", " + std::to_string(kMaxImageSide) + "] px",
                  2);
    o.image_size = [size, used = size_used] {
      *used = true;
      return std::optional<cv::Size>(size);
    };
  }
  std::string why;
  // A pipe or FIFO (nbv rig /dev/stdin < rig.yaml) is read once, into a temporary the readers
  // can open as often as they need; messages name it as given.
  StreamInput file, file2;
  if (!file.open(a.file, kMaxYamlBytes, "rig file", &why) ||
      (!a.file2.empty() && !file2.open(a.file2, kMaxYamlBytes, "rig file", &why)))
    return fail("rig", why);
  auto named = [&](std::string text) { return file2.named(file.named(std::move(text))); };
  const std::string spec = a.file2.empty() ? file.path() : file.path() + "," + file2.path();
  RigReadInfo info;
  const auto rf = readRig(spec, o, &info, &why);
  if (!rf) return fail("rig", named(nameOptions(why, kRigOptionNames)));
  for (auto& f : info.files) f = named(f);
  for (auto& n : info.notes) n = named(n);
  for (auto& w : info.warnings) w = named(w);
  RigFile rig = *rf;
  std::string kalibr_warning;
  if (!a.kalibr_results.empty()) {
    const auto sd = loadKalibrResults(a.kalibr_results, rig.rig, o.cams, &why, &kalibr_warning);
    if (!sd) return fail("rig", "--kalibr-results: " + why);
    rig.calibration_sd = *sd;
  }
  const StereoRig& r = rig.rig;
  if (!a.size.empty() && !*size_used)
    std::fprintf(stderr,
                 "nbv rig: warning: --size %s not used: the file gives its own image size "
                 "(%dx%d)\n",
                 a.size.c_str(), r.image_width, r.image_height);
  std::printf("format: %s\n", info.format.c_str());
  for (const auto& f : info.files) std::printf("file: %s\n", f.c_str());
  std::printf("image: %dx%d\n", r.image_width, r.image_height);
  std::printf("distortion model: %s\n",
              rf->model ? distortionModelName(rf->model->distortion) : "none (rectified)");
  std::printf("rectified focal length: %.4f px (input fx %.4f px)\n", r.focal_px,
              info.input_focal_px);
  std::printf("principal point: (%.4f, %.4f) px (pixel i centred at i + 0.5)\n", r.cx, r.cy);
  std::printf("baseline: %.6f m\n", r.baseline_m);
  std::printf("rotation between the cameras: %.4f deg\n", info.rotation_deg);
  for (const auto& n : info.notes) std::printf("%s\n", n.c_str());
  if (rig.calibration_sd) {
    const CalibrationUncertainty& u = *rig.calibration_sd;
    std::printf(
        "calibration_sd%s: baseline %.4f %%, focal length %.4f %%, principal point %.3f px, "
        "vertical misalignment %.3f px, horizontal misalignment %.3f px, residual distortion "
        "%.3f px\n",
        a.kalibr_results.empty() ? "" : (" (" + a.kalibr_results + ")").c_str(),
        100 * u.baseline_rel, 100 * u.focal_rel, u.principal_point_px, u.vertical_misalignment_px,
        u.horizontal_misalignment_px, u.residual_distortion_px);
  }
  if (!kalibr_warning.empty()) info.warnings.push_back(kalibr_warning);
  for (const auto& w : info.warnings)
    std::fprintf(stderr, "nbv rig: warning: %s\n", nameOptions(w, kRigOptionNames).c_str());
  if (!a.out.empty()) {
    if (!saveRigFile(a.out, rig, &why)) return fail("rig", why);
    std::printf("wrote %s\n", a.out.c_str());
  }
  return 0;
}

}  // namespace

void addRigCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<RigCmdArgs>();
  auto* sub =
      app.add_subcommand("rig", "Read a stereo calibration (" + supportedRigFormats() +
                                    "), print what nbv understood and write nbv's rig file");
  sub->add_option("FILE", a->file, "Calibration file or folder (or the first of a pair)")
      ->required();
  sub->add_option("FILE2", a->file2, "Second file of a pair (cam1/sensor.yaml, right.yaml, ...)");
  sub->add_option("--out", a->out, "Write nbv's rig file here")->check(kNonEmptyPath);
  sub->add_option("--kalibr-results", a->kalibr_results,
                  "Kalibr's <bagtag>-results-cam.txt: its standard deviations become the rig "
                  "file's calibration_sd")
      ->check(kNonEmptyPath);
  sub->add_option("--baseline-units", a->baseline_units,
                  "Metres per unit of the file's translation (e.g. 0.001 for millimetres)")
      ->check(inRange(0.0, 1000.0, true));
  sub->add_option("--square", a->square,
                  "stereo_calib files: the board's square size in metres (their T is in squares)")
      ->check(inRange(0.0, kMaxBoardLengthM, true));
  sub->add_option("--size", a->size, "Image size WxH when the file has none (stereo_calib)");
  sub->add_option("--cams", a->cams,
                  "Multi-camera chains (Kalibr): the pair to use, left then right, as I,J (default "
                  "0,1)");
  sub->add_option("--fov", a->fov,
                  "Fisheye rigs: the rectified horizontal field of view in degrees (default: the "
                  "raw focal length at the image centre)")
      ->check(inRange(0.0, 179.0, true));
  sub->callback([a, exit_code] { *exit_code = runRig(*a); });
}

}  // namespace nbv::app
