// Uses the installed nbv core: triangulates one target seen by the rectified rig (eq. 1, 7),
// fuses two measurements (eq. 3-6) and plans one step (Algorithm 1). Exits 0 when each result is
// consistent with the truth it was made from. With NBV_CONSUMER_IO (nbv::io), also writes the rig
// to a rig file and reads it back.
#include <Eigen/LU>
#include <cmath>
#include <cstdio>
#include <nbv/filter/target_estimate.hpp>
#include <nbv/planning/planner.hpp>
#include <nbv/stereo/stereo_rig.hpp>
#ifdef NBV_CONSUMER_IO
#include <cstdlib>
#include <nbv/io/rig_file.hpp>
#endif

int main() {
  const nbv::StereoRig rig;  // the paper's 1024x768, 70 deg, b = 5 cm
  const nbv::PixelNoise noise;
  const nbv::Pose2 pose{nbv::Vec2(0.0, -1.0), 0.5 * nbv::kPi};  // 1 m south, looking north
  const nbv::Vec2 target(0.05, 0.0);

  nbv::TargetMap map;
  for (const double dx : {0.0, 0.002}) {  // two views, 2 mm apart
    nbv::Pose2 p = pose;
    p.r.x() += dx;
    const nbv::StereoColumns u = nbv::project(rig, p.toCamera(target));
    const auto m = nbv::measureColumns(rig, noise, p, u.u_left, u.u_right);
    if (!m) {
      std::fprintf(stderr, "triangulation failed\n");
      return 1;
    }
    const nbv::Vec2 e = m->x_G - target;
    const double nees = e.dot(m->U_G.inverse() * e);
    std::printf("measured (%.4f, %.4f), error %.2f mm, NEES %.2f\n", m->x_G.x(), m->x_G.y(),
                1e3 * e.norm(), nees);
    if (!(nees < 13.8)) return 1;  // chi-square, 2 DOF, 99.9 %
    map.update(7, m->x_G, m->U_G);
  }
  const nbv::TargetEstimate* fused = map.find(7);
  std::printf("fused (%.4f, %.4f) after %d updates, trace %.3e m^2\n", fused->mean.x(),
              fused->mean.y(), fused->updates, fused->cov.trace());
  if (fused->updates != 2) return 1;

  nbv::PlannerOptions opt;
  opt.rig = rig;
  opt.noise = noise;
  const auto planner = nbv::makePlanner(nbv::Method::Supremum, opt);
  const nbv::PlanResult step = planner->plan(pose, {*fused});
  std::printf("next pose (%.5f, %.5f, %.4f), travel %.2e m, predicted trace %.3e m^2\n",
              step.pose.r.x(), step.pose.r.y(), step.pose.theta, step.travel_m,
              step.predicted_trace);
  if (!(step.travel_m > 0.0 && step.travel_m <= opt.step_m * (1 + 1e-9))) return 1;
  if (!(step.predicted_trace > 0.0 && step.predicted_trace < fused->cov.trace())) return 1;
#ifdef NBV_CONSUMER_IO
  nbv::RigFile file;
  file.rig = rig;
  const char* tmp = std::getenv("TMPDIR");
  const std::string path = std::string(tmp && *tmp ? tmp : "/tmp") + "/nbv_consumer_rig.yaml";
  std::string why;
  if (!nbv::saveRigFile(path, file, &why)) {
    std::fprintf(stderr, "%s\n", why.c_str());
    return 1;
  }
  const auto back = nbv::loadRigFile(path, &why);
  std::remove(path.c_str());
  if (!back || std::abs(back->rig.focal_px - rig.focal_px) > 1e-9) {
    std::fprintf(stderr, "rig file round trip failed: %s\n", why.c_str());
    return 1;
  }
  std::printf("rig file round trip: f = %.3f px\n", back->rig.focal_px);
#endif
  std::printf("ok\n");
  return 0;
}
