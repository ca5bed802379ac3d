#include "bundle_args.hpp"

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "option_checks.hpp"
#if NBV_WITH_BUNDLE
#include "nbv/bundle/bundle_adjustment.hpp"
#include "nbv/bundle/bundle_loop.hpp"
#include "nbv/bundle/bundle_report.hpp"
#endif

namespace nbv::app {

bool bundleSupported() {
  return NBV_WITH_BUNDLE != 0;
}

void BundleArgs::add(CLI::App* sub, bool replay) {
  sub->add_flag("--bundle", enabled,
                "At the end, estimate the tags, the rig's poses and the rig's correction jointly "
                "(bundle adjustment on the tag corners, lib/doc/bundle.md): bundle.json, "
                "bundle_estimates.csv, bundle_trajectory.csv and summary.json's \"bundle\"" +
                    std::string(replay ? "; without poses it estimates the trajectory" : ""));
  sub->add_option("--bundle-corner-px", corner_px,
                  "--bundle: the detector's corner noise, px (each coordinate)")
      ->capture_default_str()
      ->check(inRange(1e-4, 100.0));
  sub->add_option("--bundle-keyframe-px", keyframe_px,
                  "--bundle: how far (a tag's corner motion) a view must be from every keyframe's "
                  "to be a new keyframe, px")
      ->capture_default_str()
      ->check(inRange(0.0, 1000.0));
  if (replay)
    sub->add_option("--tag-size-m", tag_size_m,
                    "--bundle: the tags' printed size including the white border, metres "
                    "(default: estimated, one size for every tag, the scale then from the "
                    "baseline alone)")
        ->check(inRange(1e-3, 100.0));
  if (replay)
    sub->add_option("--start-pose", start_pose,
                    "--bundle, a sequence without poses: the pose x,y,theta (m, m, rad) of the "
                    "first frame that sees a tag, in targets.csv's frame (default: the origin; "
                    "the evaluation then aligns the estimates to the truth)")
        ->check(CLI::Validator(
            [](std::string& v) {
              Pose2 p;
              std::string why;
              return parsePoseOption("--start-pose", v, &p, &why) ? std::string() : why;
            },
            "X,Y,THETA"));
}

int BundleArgs::check(const std::string& command) const {
  if (!enabled && !start_pose.empty()) {
    std::cerr << "nbv " << command << ": error: --start-pose is the bundle adjustment's: give "
              << "--bundle too\n";
    return 2;
  }
  if (!enabled || bundleSupported()) return 0;
  std::cerr << "nbv " << command
            << ": error: --bundle: this nbv was built without the bundle adjustment: install "
               "Debian's libceres-dev and build nbv again\n";
  return 2;
}

struct BundleRun::Impl {
  std::string command;
  BundleArgs args;
  bool quiet = false;
  StereoRig rig;
  std::optional<Scene> scene;
  std::map<int, Vec2> truth;
  std::string family = "tag36h11";
  int border_bits = 1;
  std::optional<CalibrationUncertainty> calibration;
#if NBV_WITH_BUNDLE
  std::vector<BundleFrame> frames;
#endif
};

BundleRun::BundleRun(const std::string& command, const BundleArgs& args, bool quiet)
    : impl_(std::make_unique<Impl>()) {
  impl_->command = command;
  impl_->args = args;
  impl_->quiet = quiet;
}

BundleRun::~BundleRun() = default;

void BundleRun::setRig(const StereoRig& rig) {
  impl_->rig = rig;
}

void BundleRun::setCalibrationUncertainty(const CalibrationUncertainty& sd) {
  impl_->calibration = sd;
}

void BundleRun::setScene(const Scene& scene) {
  impl_->scene = scene;
}

void BundleRun::setTruth(const std::map<int, Vec2>& truth) {
  impl_->truth = truth;
}

void BundleRun::setFamily(const std::string& family, int border_bits) {
  impl_->family = family;
  impl_->border_bits = border_bits;
}

void BundleRun::add(int frame, const Pose2* odometry, const Pose2* truth,
                    const FrameReport& report) {
#if NBV_WITH_BUNDLE
  impl_->frames.push_back(bundleFrameOf(frame, odometry, truth, report));
#else
  (void)frame, (void)odometry, (void)truth, (void)report;
#endif
}

bool BundleRun::finish(const std::string& dir, nlohmann::json* extra, std::string* why) {
#if NBV_WITH_BUNDLE
  std::string local_why;
  if (!why) why = &local_why;
  Impl& m = *impl_;
  BundleLoopSettings settings;
  settings.corner_px = m.args.corner_px;
  settings.keyframe_px = m.args.keyframe_px;
  settings.threads = 2;
  settings.calibration = m.calibration;
  BundleOptions o = bundleLoopOptions(m.rig, m.scene ? &*m.scene : nullptr, settings, m.family,
                                      m.border_bits, m.args.tag_size_m);
  bool any_odometry = false;
  for (const BundleFrame& f : m.frames) any_odometry = any_odometry || f.odometry.has_value();
  const std::string tag = "nbv " + m.command + ": bundle adjustment: ";
  const bool start_given = !m.args.start_pose.empty();
  if (start_given) {
    std::string bad;
    parsePoseOption("--start-pose", m.args.start_pose, &o.start, &bad);  // checked when parsed
    if (any_odometry)
      std::fprintf(stderr, "%swarning: --start-pose not used: the sequence has poses\n",
                   tag.c_str());
  }
  BundleResult r;
  int last_iter = -1;
  const bool ok = bundleAdjust(
      m.frames, o, &r,
      [&](const BundleProgress& p) {
        if (m.quiet) return;
        if (p.stage == "solve" && p.iteration != last_iter && p.iteration % 5 == 0) {
          last_iter = p.iteration;
          std::fprintf(stderr, "%siteration %d, cost %.6g\n", tag.c_str(), p.iteration, p.cost);
        } else if (p.stage != "solve") {
          std::fprintf(stderr, "%s%s\n", tag.c_str(), p.stage.c_str());
        }
      },
      why);
  if (!ok) {
    // Nothing to estimate (no tag seen in both eyes) is the run's own warning, not a failure:
    // the rest of the outputs stand, and summary.json says why there is no bundle estimate.
    std::fprintf(stderr, "%swarning: no estimate: %s\n", tag.c_str(), why->c_str());
    (*extra)["bundle"] = {{"error", *why}};
    return true;
  }
  // Without poses the estimates are in the first keyframe's frame: placed by --start-pose, else
  // at the origin, and then moved onto the truth before they are compared with it.
  const bool align = !any_odometry && !start_given;
  std::optional<BundleEvaluation> ev;
  if (!m.truth.empty()) ev = evaluateBundle(r, m.truth, align);
  const nlohmann::json j = bundleJson(r, o, m.truth, ev);
  if (!writeBundleFiles(dir, r, m.truth, j, ev, why)) return false;
  nlohmann::json s = j;
  s.erase("targets");  // in bundle.json and bundle_estimates.csv
  (*extra)["bundle"] = s;
  if (!m.quiet) {
    std::fprintf(stderr,
                 "%s%d keyframes of %d frames, %d iterations, %.2f s + %.2f s covariance; "
                 "reprojection RMS %.3f px; baseline %+.3f%% focal %+.3f%%\n",
                 tag.c_str(), r.keyframes, r.frames, r.iterations, r.solve_s, r.covariance_s,
                 r.final_rms_px, 100 * r.rig.baseline_rel, 100 * r.rig.focal_rel);
    if (ev)
      std::fprintf(stderr, "%smean error %.3f mm, mean NEES %.2f, %.0f%% inside 95%%%s\n",
                   tag.c_str(), 1e3 * ev->mean_error_m, ev->mean_nees, 100 * ev->inside_95,
                   ev->aligned ? " (aligned to the truth: the sequence has no poses)" : "");
  }
  return true;
#else
  (void)dir, (void)extra;
  if (why) *why = "--bundle: this nbv was built without the bundle adjustment";
  return false;
#endif
}

}  // namespace nbv::app
