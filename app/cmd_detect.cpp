// nbv detect: one stereo pair in, each tag's rectified columns, position in the rig frame and
// covariance per fusion out (CSV on stdout, or JSON); --mono lists the tags of single images.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.hpp"
#include "nbv/detect/tag_family.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/detector_noise_file.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/io/sequence.hpp"
#include "nbv/io/shared_errors_file.hpp"
#include "nbv/pipeline/pair_detection.hpp"
#include "nbv/pipeline/session_frame.hpp"
#include "nbv/viz/frame.hpp"
#include "nbv/viz/png.hpp"
#include "stream_input.hpp"

namespace nbv::app {
namespace {

struct DetectArgs {
  std::vector<std::string> images;
  std::string rig, annotate, noise, calibration_sd;
  bool json = false, mono = false, no_refine_edges = false, no_fit_edges = false;
  double sigma_px = 0.25;
  DetectorOptions detector;
  TagArgs tags;
};

constexpr Fusion kFusions[] = {Fusion::Kalman, Fusion::Cells, Fusion::Subpixel};

std::string num(double v) {
  return csv::formatDouble(v);
}

std::string tagsTried(const DetectorOptions& d) {
  return d.family + " with a " + std::to_string(d.border_bits) + "-bit border";
}

// CSV: one row per tag seen in both eyes.
void printCsv(const PairDetection& p) {
  std::ostringstream os;
  os << "id,u_left,v_left,u_right,v_right,x_left,x_right,disparity_px,margin_left,margin_right";
  for (Fusion f : kFusions) {
    const std::string n = toString(f);
    os << "," << n << "_x," << n << "_z," << n << "_cov_xx," << n << "_cov_xz," << n << "_cov_zz";
  }
  os << "\n";
  for (const PairTag& t : p.tags) {
    const TagMeasurement& m = t.measurement;
    os << m.id << "," << num(m.left.centre.x) << "," << num(m.left.centre.y) << ","
       << num(m.right.centre.x) << "," << num(m.right.centre.y) << "," << num(m.m.x_left) << ","
       << num(m.m.x_right) << "," << num(m.left.centre.x - m.right.centre.x) << ","
       << num(m.left.decision_margin) << "," << num(m.right.decision_margin);
    for (Fusion f : kFusions) {
      const auto e = t.fused.find(f);
      if (e == t.fused.end()) {
        os << ",,,,,";
        continue;
      }
      const TargetEstimate& x = e->second;
      os << "," << num(x.mean.x()) << "," << num(x.mean.y()) << "," << num(x.cov(0, 0)) << ","
         << num(x.cov(0, 1)) << "," << num(x.cov(1, 1));
    }
    os << "\n";
  }
  std::cout << os.str();
}

nlohmann::json detectionJson(const TagDetection& d) {
  nlohmann::json corners = nlohmann::json::array();
  for (const auto& c : d.corners) corners.push_back({c.x, c.y});
  return {{"u", d.centre.x},
          {"v", d.centre.y},
          {"corners", corners},
          {"hamming", d.hamming},
          {"margin", d.decision_margin}};
}

void printJson(const PairDetection& p, const DetectorOptions& d, const SharedErrors& shared,
               const std::string& source) {
  nlohmann::json tags = nlohmann::json::array();
  for (const PairTag& t : p.tags) {
    const TagMeasurement& m = t.measurement;
    nlohmann::json fusions = nlohmann::json::object();
    for (const auto& [f, e] : t.fused)
      fusions[toString(f)] = {{"x", e.mean.x()},
                              {"z", e.mean.y()},
                              {"cov", {{e.cov(0, 0), e.cov(0, 1)}, {e.cov(1, 0), e.cov(1, 1)}}},
                              {"sqrt_trace_m", std::sqrt(e.cov.trace())}};
    tags.push_back({{"id", m.id},
                    {"left", detectionJson(m.left)},
                    {"right", detectionJson(m.right)},
                    {"x_left", m.m.x_left},
                    {"x_right", m.m.x_right},
                    {"disparity_px", m.left.centre.x - m.right.centre.x},
                    {"fusions", fusions}});
  }
  nlohmann::json rejected = nlohmann::json::array();
  for (const Rejection& r : p.result.rejections)
    rejected.push_back({{"id", r.id}, {"reason", toString(r.reason)}, {"detail", r.detail}});
  nlohmann::json out{
      {"family", d.family},
      {"border_bits", d.border_bits},
      {"frame", "rig: x right, z forward, metres; origin midway between the optical centres"},
      {"rectified", p.rectified},
      {"rig",
       {{"image_width", p.rig.image_width},
        {"image_height", p.rig.image_height},
        {"focal_px", p.rig.focal_px},
        {"cx", p.rig.cx},
        {"cy", p.rig.cy},
        {"baseline_m", p.rig.baseline_m}}},
      {"detections", {{"left", p.detections_left.size()}, {"right", p.detections_right.size()}}},
      {"tags", tags},
      {"rejected", rejected}};
  if (shared.active()) out["shared_errors"] = sharedErrorsJson(shared, source);
  std::cout << out.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
}

bool writeAnnotated(const std::string& path, const PairDetection& p, std::string* why) {
  char caption[200];
  std::snprintf(caption, sizeof caption, "%zu tags in both eyes (left %zu, right %zu)%s",
                p.tags.size(), p.detections_left.size(), p.detections_right.size(),
                p.rectified ? ", rectified" : "");
  const cv::Mat frame = viz::composeFrame(
      viz::annotateImage(p.left, tagAnnotations(p.detections_left, p.result, p.rig)),
      viz::annotateImage(p.right, tagAnnotations(p.detections_right, p.result, p.rig)), cv::Mat(),
      caption);
  return viz::writePng(path, frame, why);
}

// A CSV field as RFC 4180 quotes it (a comma, quote or line break in a path).
std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// --mono: the tags of each image, in the library's pixel convention.
int runMono(const DetectArgs& a, const DetectorOptions& d) {
  std::string why;
  const auto detector = AprilTagDetector::create(d, &why);
  if (!detector) return fail("detect", why, 2);
  std::ostringstream os;
  os << "image,id,hamming,margin,u,v,x0,y0,x1,y1,x2,y2,x3,y3\n";
  std::size_t found = 0;
  for (const std::string& path : a.images) {
    const auto image = readDetectionImage(path, &why);
    if (!image) return fail("detect", why);
    std::string note;
    const auto gray = toGray8(*image, &note);
    if (!gray) return fail("detect", path + ": " + note);
    for (const TagDetection& t : detector->detect(*gray)) {
      ++found;
      os << csvField(path) << "," << t.id << "," << t.hamming << "," << num(t.decision_margin)
         << "," << num(t.centre.x) << "," << num(t.centre.y);
      for (const auto& c : t.corners) os << "," << num(c.x) << "," << num(c.y);
      os << "\n";
    }
  }
  std::cout << os.str();
  if (found == 0) {
    std::cerr << "nbv detect: no tag found (tried " << tagsTried(d) << ")\n";
    return kExitNoDetection;
  }
  return 0;
}

int runDetect(const DetectArgs& a) {
  std::string why;
  DetectorOptions d = a.detector;
  d.refine_edges = !a.no_refine_edges;
  d.fit_edges = !a.no_fit_edges;
  if (!a.tags.resolve(&d.family, &d.border_bits, &why)) return fail("detect", why, 2);
  if (!d.isValid(&why))
    return fail("detect",
                nameOptions(why, {{"decimate", "--decimate"},
                                  {"blur_sigma", "--blur-sigma"},
                                  {"max_hamming", "--max-hamming"},
                                  {"sharpening", "--sharpening"},
                                  {"min_decision_margin", "--min-margin"}}),
                2);
  if (a.mono) {
    if (!a.rig.empty() || !a.annotate.empty() || a.json)
      return fail("detect", "--mono takes images only (no --rig, --annotate or --json)", 2);
    return runMono(a, d);
  }
  if (a.images.size() != 2)
    return fail("detect",
                "give two images, LEFT RIGHT (got " + std::to_string(a.images.size()) +
                    "; --mono lists the tags of single images)",
                2);
  if (a.rig.empty()) return fail("detect", "--rig is required for a stereo pair", 2);
  const auto rig = loadRigFileOrStream(a.rig, &why);
  if (!rig) return fail("detect", "--rig " + nameRigOptions(why));  // a file fault: 1
  PairDetectionOptions o;
  o.detector = d;
  o.noise = PixelNoise{a.sigma_px, a.sigma_px};
  o.detector_noise = builtInNoise(false, d.fit_edges);
  // The calibration's uncertainty the fusions consider (lib/doc/fusions.md, "Where the
  // uncertainty comes from"): --calibration-sd, else the rig file's calibration_sd, else the
  // stated default; `none` turns it off (the covariances of before).
  std::string source;
  if (!a.calibration_sd.empty()) {
    bool file_error = false;
    if (!parseCalibrationSdText(a.calibration_sd, &o.shared.calibration, &why, &file_error))
      return fail("detect", "--calibration-sd " + a.calibration_sd + ": " + why,
                  file_error ? 1 : 2);
    source = "--calibration-sd " + a.calibration_sd;
  } else if (rig->calibration_sd) {
    o.shared.calibration = *rig->calibration_sd;
    source = a.rig + " (calibration_sd)";
  } else {
    o.shared.calibration = defaultCalibrationUncertainty();
    source = "the stated default";
  }
  if (!a.noise.empty()) {
    const auto model = loadDetectorNoise(a.noise, &why);
    if (!model) return fail("detect", "--noise " + why);
    o.detector_noise = *model;
  }
  const auto left = readDetectionImage(a.images[0], &why);
  if (!left) return fail("detect", why);
  const auto right = readDetectionImage(a.images[1], &why);
  if (!right) return fail("detect", why);
  const auto p = detectStereoPair(*left, *right, *rig, o, &why);
  if (!p) return fail("detect", why);
  if (!p->conversion.empty()) std::cerr << "nbv detect: note: " << p->conversion << "\n";
  for (const Rejection& r : p->result.rejections)
    std::cerr << "nbv detect: tag " << r.id << " left out: " << toString(r.reason) << " ("
              << r.detail << ")\n";
  if (!a.annotate.empty() && !writeAnnotated(a.annotate, *p, &why))
    return fail("detect", "--annotate " + why);
  if (a.json)
    printJson(*p, d, o.shared, source);
  else
    printCsv(*p);
  if (p->tags.empty()) {
    // Tags seen in both images but every one rejected: say so, with the reasons counted, rather
    // than "no tag found" (the same image given twice has zero disparity everywhere).
    std::map<std::string, int> both;
    for (const Rejection& r : p->result.rejections)
      if (r.reason != RejectReason::OneImageOnly) ++both[toString(r.reason)];
    if (both.empty()) {
      std::cerr << "nbv detect: no tag found in both images (tried " << tagsTried(d) << "; left "
                << p->detections_left.size() << ", right " << p->detections_right.size()
                << " detections)\n";
    } else {
      std::cerr << "nbv detect: no tag localized: " << p->detections_left.size() << " left and "
                << p->detections_right.size() << " right detections, every tag rejected (";
      bool first = true;
      for (const auto& [reason, n] : both) {
        std::cerr << (first ? "" : ", ") << n << " " << reason;
        first = false;
      }
      std::cerr << ")";
      if (both.count(toString(RejectReason::NonPositiveDisparity))) {
        const bool same = left->size() == right->size() && left->type() == right->type() &&
                          cv::norm(*left, *right, cv::NORM_INF) == 0.0;
        std::cerr << (same ? "; the two images are identical (zero disparity): give the left and "
                             "the right image of one pair"
                           : "; a disparity <= 0: are the left and right images swapped?");
      }
      std::cerr << "\n";
    }
    return kExitNoDetection;
  }
  return 0;
}

}  // namespace

void addDetectCommand(CLI::App& app, int* exit_code) {
  auto a = std::make_shared<DetectArgs>();
  auto* sub = app.add_subcommand(
      "detect",
      "One stereo pair: each tag's rectified centre columns, position in the rig frame and "
      "covariance per fusion (CSV on stdout); exit 3 when no tag is found in both images");
  sub->add_option("LEFT RIGHT", a->images, "The left and right image (with --mono: any images)")
      ->required()
      ->expected(1, -1);
  sub->add_option("--rig", a->rig,
                  "Rig: a file, a pair A,B or a folder, any format nbv rig reads; raw images are "
                  "rectified when it holds the full model");
  sub->add_flag("--json", a->json, "JSON instead of CSV, with the corners and rejections");
  sub->add_option("--annotate", a->annotate, "Write the annotated pair to this PNG file");
  sub->add_flag("--mono", a->mono,
                "List the tags of each image (image,id,hamming,margin,u,v,corners; the "
                "AprilTag library's pixel convention), no rig");
  sub->add_option("--noise", a->noise,
                  "Detector noise file of the subpixel fusion (nbv detector-noise; default: the "
                  "built-in constants)");
  sub->add_option("--calibration-sd", a->calibration_sd,
                  "The calibration's standard deviations the fusions consider: none (or 0), "
                  "default, KEY=VALUE,... (calibration_sd keys, others 0) or a YAML file with a "
                  "calibration_sd map (default: the rig file's calibration_sd, else the stated "
                  "default)");
  sub->add_option("--sigma-px", a->sigma_px, "Pixel noise sigma of Q (kalman) [px]")
      ->capture_default_str()
      ->check(inRange(0.0, kMaxNoisePx, true));
  sub->add_option("--decimate", a->detector.decimate, "AprilTag quad decimation (1: full)")
      ->capture_default_str()
      ->check(inRange(1.0, kMaxDecimate));
  sub->add_option("--blur-sigma", a->detector.blur_sigma, "AprilTag quad_sigma (blur) [px]")
      ->capture_default_str()
      ->check(inRange(0.0, 10.0));
  sub->add_option("--max-hamming", a->detector.max_hamming, "Bits corrected when decoding")
      ->capture_default_str()
      ->check(inIntRange(0, 2));
  sub->add_option("--sharpening", a->detector.sharpening, "AprilTag decode_sharpening")
      ->capture_default_str()
      ->check(inRange(0.0, 10.0));
  sub->add_option("--min-margin", a->detector.min_decision_margin,
                  "Stereo: drop detections below this decision margin")
      ->capture_default_str()
      ->check(inRange(0.0, 1000.0));
  sub->add_flag("--no-refine-edges", a->no_refine_edges,
                "Do not snap quad edges to image gradients (the AprilTag regression test's "
                "setting)");
  sub->add_flag("--no-fit-edges", a->no_fit_edges, kNoFitEdgesHelp);
  a->tags.add(sub);
  sub->callback([a, exit_code] { *exit_code = runDetect(*a); });
}

}  // namespace nbv::app
