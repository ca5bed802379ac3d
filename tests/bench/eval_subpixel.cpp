// Offline evaluation of the subpixel fusion on the observation logs of `nbv run` (or replay): the
// continuous columns u_left/u_right of every row are fused with the rig poses of the log, and the
// final estimates are compared with true_x/true_y. Prints, per log and over all logs, the mean
// error, mean NEES, the fraction of tags inside their 95% ellipse (NEES < 5.99), the errors after
// 100, 500 and 1500 frames (beside the log's own Kalman estimate on integer pixels), and the
// estimate time per observation.
//
//   eval_subpixel [--noise FILE | --fit] [--bias estimate|consider] [--rig FILE] RUN_DIR...
//
// RUN_DIR holds observations.csv. --fit fits the noise model to the logs' own residuals against
// the truth first (a check of the study's constants on closed-loop data; not a fair estimate of
// the fusion's accuracy). Without --noise or --fit the built-in DetectorNoise defaults are used;
// without --rig the paper's rig (every scene of data/ and `nbv scene --random` use it).
#include <Eigen/Cholesky>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "nbv/filter/subpixel_fusion.hpp"
#include "nbv/io/observation_log.hpp"
#include "nbv/io/rig_file.hpp"
#include "nbv/study/detector_noise_study.hpp"

using namespace nbv;

namespace {

const int kCheckpoints[] = {100, 500, 1500};

struct TagResult {
  double error = NAN, nees = NAN, kalman_error = NAN, kalman_nees = NAN;
  double at[3] = {NAN, NAN, NAN}, kalman_at[3] = {NAN, NAN, NAN};
  double sqrt_trace = NAN;
};

double neesOf(const Vec2& e, const Mat2& P) {
  return e.dot(P.ldlt().solve(e));
}

}  // namespace

int main(int argc, char** argv) {
  std::string noise_file, rig_file;
  SubpixelOptions opt;
  std::vector<std::string> runs;
  bool fit = false;
  double clock_px = -1.0;  // --clock-px V: override the model's step_image_px
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--noise" && i + 1 < argc) {
      noise_file = argv[++i];
    } else if (a == "--fit") {
      fit = true;
    } else if (a == "--clock-px" && i + 1 < argc) {
      clock_px = std::atof(argv[++i]);
    } else if (a == "--rig" && i + 1 < argc) {
      rig_file = argv[++i];
    } else if (a == "--bias" && i + 1 < argc) {
      const std::string b = argv[++i];
      if (b != "estimate" && b != "consider") {
        std::fprintf(stderr, "--bias must be estimate or consider\n");
        return 2;
      }
      opt.bias = b == "estimate" ? BiasHandling::Estimate : BiasHandling::Consider;
    } else if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "unknown option %s\n", a.c_str());
      return 2;
    } else {
      runs.push_back(a);
    }
  }
  if (runs.empty()) {
    std::fprintf(stderr,
                 "usage: eval_subpixel [--noise FILE] [--bias estimate|consider] [--rig FILE] "
                 "RUN_DIR...\n");
    return 2;
  }
  std::string why;
  DetectorNoise noise;
  if (!noise_file.empty()) {
    auto n = loadDetectorNoise(noise_file, &why);
    if (!n) {
      std::fprintf(stderr, "%s\n", why.c_str());
      return 1;
    }
    noise = *n;
  }
  StereoRig rig;
  if (!rig_file.empty()) {
    auto r = loadRigFile(rig_file, &why);
    if (!r) {
      std::fprintf(stderr, "%s\n", why.c_str());
      return 1;
    }
    rig = r->rig;
  }
  if (fit) {
    std::vector<ResidualSeries> series;
    for (const auto& dir : runs) {
      auto rows = readObservationLog(dir + "/observations.csv", &why);
      if (!rows) {
        std::fprintf(stderr, "%s\n", why.c_str());
        return 1;
      }
      std::map<int, std::pair<int, ResidualSeries>> open;  // id -> (last frame, series)
      for (const auto& r : *rows) {
        if (!r.truth) continue;
        auto u = projectGlobal(rig, r.camera, *r.truth);
        if (!u) continue;
        auto& [last, s] = open[r.tag_id];
        if (s.size() > 0 && r.frame != last + 1) {
          series.push_back(s);
          s = ResidualSeries{};
        }
        s.left.push_back(r.u_left - u->x());
        s.right.push_back(r.u_right - u->y());
        last = r.frame;
      }
      for (auto& [id, ls] : open) series.push_back(ls.second);
    }
    if (!fitDetectorNoise(series, &noise, &why)) {
      std::fprintf(stderr, "%s\n", why.c_str());
      return 1;
    }
  }
  if (clock_px >= 0.0) noise.step_image_px = clock_px;
  std::printf(
      "noise: mu %.4f/%.4f  s_b %.4f phi_b %.4f  s_c %.4f/%.4f  phi %.3f/%.3f  s_w %.4f/%.4f px; "
      "bias %s\n",
      noise.left.mean_px, noise.right.mean_px, noise.sigma_bias_px, noise.phi_bias,
      noise.left.sigma_ar_px, noise.right.sigma_ar_px, noise.left.phi, noise.right.phi,
      noise.left.sigma_white_px, noise.right.sigma_white_px,
      opt.bias == BiasHandling::Estimate ? "estimate" : "consider");
  std::vector<TagResult> all;
  double seconds = 0.0;
  long observations = 0;
  for (const auto& dir : runs) {
    auto rows = readObservationLog(dir + "/observations.csv", &why);
    if (!rows) {
      std::fprintf(stderr, "%s\n", why.c_str());
      return 1;
    }
    SubpixelFusion fusion(rig, noise, opt);
    std::map<int, TagResult> tags;
    std::map<int, Vec2> truth;
    std::map<int, ObservationRow> last_kalman;
    std::size_t i = 0;
    int next_cp = 0;
    auto checkpoint = [&](int c) {
      for (auto& [id, t] : tags) {
        const TargetEstimate* e = fusion.find(id);
        if (e && truth.count(id)) t.at[c] = (e->mean - truth[id]).norm();
        if (last_kalman.count(id) && truth.count(id))
          t.kalman_at[c] = (*last_kalman[id].estimate - truth[id]).norm();
      }
    };
    while (i < rows->size()) {
      const int frame = (*rows)[i].frame;
      while (next_cp < 3 && frame >= kCheckpoints[next_cp]) checkpoint(next_cp++);
      for (; i < rows->size() && (*rows)[i].frame == frame; ++i) {
        const ObservationRow& r = (*rows)[i];
        const auto t0 = std::chrono::steady_clock::now();
        const TargetEstimate* e =
            fusion.update(r.tag_id, r.frame, r.camera, r.u_left, r.u_right, &why);
        seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++observations;
        if (!e) std::fprintf(stderr, "%s: frame %d: %s\n", dir.c_str(), r.frame, why.c_str());
        tags[r.tag_id];
        if (r.truth) truth[r.tag_id] = *r.truth;
        if (r.estimate) last_kalman[r.tag_id] = r;  // rows without an estimate: none yet
      }
    }
    const int last_frame = rows->empty() ? 0 : rows->back().frame;
    while (next_cp < 3 && last_frame + 1 >= kCheckpoints[next_cp]) checkpoint(next_cp++);
    std::printf(
        "%s\n  tag  err_mm   nees  sqrtTrP_mm | err@100 @500 @1500 (mm) | kalman err_mm "
        "nees\n",
        dir.c_str());
    for (auto& [id, t] : tags) {
      const TargetEstimate* e = fusion.find(id);
      if (!e || !truth.count(id) || !last_kalman.count(id)) continue;
      const Vec2 err = e->mean - truth[id];
      t.error = err.norm();
      t.nees = neesOf(err, e->cov);
      t.sqrt_trace = std::sqrt(e->cov.trace());
      const ObservationRow& k = last_kalman[id];
      t.kalman_error = (*k.estimate - truth[id]).norm();
      t.kalman_nees = neesOf(*k.estimate - truth[id], *k.covariance);
      std::printf("  %3d  %6.3f %6.2f  %6.3f     | %6.3f %6.3f %6.3f       | %6.3f %8.1f\n", id,
                  1e3 * t.error, t.nees, 1e3 * t.sqrt_trace, 1e3 * t.at[0], 1e3 * t.at[1],
                  1e3 * t.at[2], 1e3 * t.kalman_error, t.kalman_nees);
      all.push_back(t);
    }
  }
  if (all.empty()) {
    std::fprintf(stderr, "no target with ground truth in the logs\n");
    return 1;
  }
  auto meanOf = [&](auto get) {
    double s = 0;
    int n = 0;
    for (const auto& t : all)
      if (std::isfinite(get(t))) {
        s += get(t);
        ++n;
      }
    return n ? s / n : NAN;
  };
  int inside = 0;
  for (const auto& t : all) inside += t.nees < 5.991 ? 1 : 0;
  std::printf("\nall %zu tags of %zu logs\n", all.size(), runs.size());
  std::printf(
      "  subpixel: mean error %.3f mm, mean NEES %.2f, inside 95%% ellipse %.0f%%, mean "
      "sqrt(tr P) %.3f mm\n",
      1e3 * meanOf([](const TagResult& t) { return t.error; }),
      meanOf([](const TagResult& t) { return t.nees; }),
      100.0 * inside / static_cast<double>(all.size()),
      1e3 * meanOf([](const TagResult& t) { return t.sqrt_trace; }));
  std::printf("  subpixel error after 100/500/1500 frames: %.3f / %.3f / %.3f mm\n",
              1e3 * meanOf([](const TagResult& t) { return t.at[0]; }),
              1e3 * meanOf([](const TagResult& t) { return t.at[1]; }),
              1e3 * meanOf([](const TagResult& t) { return t.at[2]; }));
  std::printf(
      "  kalman (log): mean error %.3f mm, mean NEES %.1f; after 100/500/1500 frames "
      "%.3f / %.3f / %.3f mm\n",
      1e3 * meanOf([](const TagResult& t) { return t.kalman_error; }),
      meanOf([](const TagResult& t) { return t.kalman_nees; }),
      1e3 * meanOf([](const TagResult& t) { return t.kalman_at[0]; }),
      1e3 * meanOf([](const TagResult& t) { return t.kalman_at[1]; }),
      1e3 * meanOf([](const TagResult& t) { return t.kalman_at[2]; }));
  std::printf("  estimate time %.2f us per observation (%ld observations)\n",
              1e6 * seconds / static_cast<double>(observations), observations);
  return 0;
}
