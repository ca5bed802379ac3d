#include "nbv/calib/stereo_calibration.hpp"

#include "nbv/io/image_file.hpp"
#include "nbv/io/rectify.hpp"

#include <glob.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

namespace nbv::calib {
namespace {

std::string sizeText(const cv::Size& s) {
  return std::to_string(s.width) + "x" + std::to_string(s.height);
}

std::string fixed(double v, int digits) {
  std::ostringstream o;
  o << std::fixed << std::setprecision(digits) << v;
  return o.str();
}

// Board points seen in both images of a pair, matched by board point index.
struct PairPoints {
  std::vector<cv::Point3f> object;
  std::vector<cv::Point2f> left, right;
};

PairPoints commonPoints(const BoardSpec& board, const BoardDetection& l, const BoardDetection& r) {
  std::map<int, cv::Point2f> right;
  for (size_t i = 0; i < r.ids.size(); ++i) right[r.ids[i]] = r.image_points[i];
  PairPoints out;
  for (size_t i = 0; i < l.ids.size(); ++i) {
    auto it = right.find(l.ids[i]);
    if (it == right.end()) continue;
    out.object.push_back(board.point(l.ids[i]));
    out.left.push_back(l.image_points[i]);
    out.right.push_back(it->second);
  }
  return out;
}

// findChessboardCorners may list the corners of a view from either end. In a horizontal rig a
// corner has about the same row in both images: when the reversed right list matches the left
// rows better, reverse it so that both follow the same board numbering.
void alignChessboardOrder(BoardDetection* l, BoardDetection* r) {
  const auto& a = l->image_points;
  auto& b = r->image_points;
  double same = 0.0, reversed = 0.0;
  for (size_t i = 0; i < a.size(); ++i) {
    same += std::pow(a[i].y - b[i].y, 2) + 0.1 * std::pow(a[i].x - b[i].x, 2);
    const auto& c = b[b.size() - 1 - i];
    reversed += std::pow(a[i].y - c.y, 2) + 0.1 * std::pow(a[i].x - c.x, 2);
  }
  if (reversed < same) std::reverse(b.begin(), b.end());
}

int modelFlags(const CalibrationOptions& o) {
  int flags = 0;
  if (o.fix_k3) flags |= cv::CALIB_FIX_K3;
  if (o.zero_tangent) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  return flags;
}

}  // namespace

std::optional<std::vector<std::string>> expandImageList(const std::vector<std::string>& items,
                                                        std::string* why) {
  std::vector<std::string> out;
  for (const auto& item : items) {
    if (item.find_first_of("*?[") == std::string::npos) {
      out.push_back(item);
      continue;
    }
    glob_t g{};
    const int rc = ::glob(item.c_str(), 0, nullptr, &g);
    if (rc != 0) {
      globfree(&g);
      if (why) *why = "no file matches '" + item + "'";
      return std::nullopt;
    }
    std::vector<std::string> matches(g.gl_pathv, g.gl_pathv + g.gl_pathc);
    globfree(&g);
    std::sort(matches.begin(), matches.end());
    out.insert(out.end(), matches.begin(), matches.end());
  }
  return out;
}

std::optional<std::vector<StereoImages>> loadStereoPairs(const std::vector<std::string>& left,
                                                         const std::vector<std::string>& right,
                                                         std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<std::vector<StereoImages>> {
    if (why) *why = what;
    return std::nullopt;
  };
  if (left.empty() && right.empty()) return fail("no images given");
  if (left.size() != right.size())
    return fail("unmatched left and right lists: " + std::to_string(left.size()) +
                " left image(s) but " + std::to_string(right.size()) + " right image(s)");
  if (left.size() > kMaxCalibrationPairs)
    return fail(std::to_string(left.size()) + " stereo pairs given; a calibration takes at most " +
                std::to_string(kMaxCalibrationPairs) +
                " (its cost grows with the cube of the views): give a spread subset");
  // Every header first (nothing decoded): a bomb or an oversized image among the last pairs is
  // refused before the first is read.
  // "<name>: cannot read image (<the reader's reason>)".
  auto unreadable = [&](const std::string& name, std::string bad) {
    if (bad.rfind(name + ": ", 0) == 0) bad = bad.substr(name.size() + 2);
    return fail(name + ": cannot read image (" + bad + ")");
  };
  for (const auto* list : {&left, &right})
    for (const std::string& name : *list) {
      std::string bad;
      if (!readImageHeader(name, &bad)) return unreadable(name, bad);
    }
  std::vector<StereoImages> out;
  for (size_t i = 0; i < left.size(); ++i) {
    StereoImages v;
    v.left_name = left[i];
    v.right_name = right[i];
    for (Eye eye : kEyes) {
      const std::string& name = eye == Eye::Left ? left[i] : right[i];
      // The one image reader: header checked (any name) against the detection limit first.
      std::string bad;
      const auto read = readImage(name, &bad, cv::IMREAD_GRAYSCALE);
      if (!read) return unreadable(name, bad);
      const cv::Mat& img = *read;
      if (img.cols < kMinImageSide || img.rows < kMinImageSide)
        return fail(name + ": image " + std::to_string(img.cols) + "x" + std::to_string(img.rows) +
                    " px is below the minimum of " + std::to_string(kMinImageSide) +
                    " px per side");
      (eye == Eye::Left ? v.left : v.right) = img;
    }
    out.push_back(std::move(v));
  }
  return out;
}

bool CalibrationOptions::isValid(std::string* why) const {
  auto fail = [&](const std::string& what) {
    if (why) *why = what;
    return false;
  };
  if (min_views < 2) return fail("min_views must be >= 2 (got " + std::to_string(min_views) + ")");
  if (min_common_points < 4)
    return fail("min_common_points must be >= 4 (got " + std::to_string(min_common_points) + ")");
  if (!(rectify_alpha == -1.0 || (rectify_alpha >= 0.0 && rectify_alpha <= 1.0)))
    return fail("rectify alpha must be -1 or in [0, 1] (got " + std::to_string(rectify_alpha) +
                ")");
  if (!(detect.quad_decimate >= 1.0f)) return fail("quad decimate must be >= 1");
  return true;
}

namespace {

bool failWith(std::string* why, const std::string& what) {
  if (why) *why = what;
  return false;
}

void say(const ProgressFn& progress, const std::string& msg) {
  if (progress) progress(msg);
}

bool stopRequested(const std::atomic<bool>* stop) {
  return stop && stop->load();
}

// 1. Image sizes: every image must have the size of the first.
bool checkImageSizes(const std::vector<StereoImages>& views, std::string* why) {
  const cv::Size size = views.front().left.size();
  auto sameSize = [&](const cv::Mat& img, const std::string& name) {
    if (img.size() == size) return true;
    return failWith(why, name + ": image size " + sizeText(img.size()) +
                             " differs from the first image's " + sizeText(size) + " (" +
                             views.front().left_name + ")");
  };
  for (const auto& v : views) {
    if (v.left.empty()) return failWith(why, v.left_name + ": empty image");
    if (v.right.empty()) return failWith(why, v.right_name + ": empty image");
    if (!sameSize(v.left, v.left_name) || !sameSize(v.right, v.right_name)) return false;
  }
  return true;
}

// The board points of the pairs in use, and each camera's own views (also those the other
// camera missed) for its mono calibration.
struct Detections {
  std::vector<PairPoints> pairs;  // used pairs
  std::vector<size_t> pair_view;  // index into views of each used pair
  std::vector<std::vector<cv::Point3f>> mono_obj[2];
  std::vector<std::vector<cv::Point2f>> mono_img[2];
};

// 2. Detection in both images of view i; the pair counts with enough points seen in both.
ViewReport detectView(const StereoImages& view, size_t i, const BoardSpec& board,
                      const CalibrationOptions& options, Detections* det) {
  ViewReport rep;
  rep.left_name = view.left_name;
  rep.right_name = view.right_name;
  std::string wl, wr;
  auto dl = detectBoard(view.left, board, options.detect, &wl);
  auto dr = detectBoard(view.right, board, options.detect, &wr);
  for (int k = 0; k < 2; ++k) {
    const auto& d = k == 0 ? dl : dr;
    if (!d || static_cast<int>(d->ids.size()) < options.min_common_points) continue;
    std::vector<cv::Point3f> obj;
    for (int id : d->ids) obj.push_back(board.point(id));
    det->mono_obj[k].push_back(obj);
    det->mono_img[k].push_back(d->image_points);
  }
  if (!dl || !dr) {
    rep.reason = !dl && !dr ? "board not found in either image (" + wl + ")"
                 : !dl      ? "board not found in the left image (" + wl + ")"
                            : "board not found in the right image (" + wr + ")";
    return rep;
  }
  if (board.type == BoardType::Chessboard) alignChessboardOrder(&*dl, &*dr);
  PairPoints pp = commonPoints(board, *dl, *dr);
  rep.points = static_cast<int>(pp.object.size());
  if (rep.points < options.min_common_points) {
    rep.reason = "only " + std::to_string(rep.points) + " board points seen in both images (need " +
                 std::to_string(options.min_common_points) + ")";
    return rep;
  }
  rep.used = true;
  det->pairs.push_back(std::move(pp));
  det->pair_view.push_back(i);
  return rep;
}

std::string tooFewViews(size_t n, size_t given, const CalibrationOptions& options) {
  return "only " + std::to_string(n) + " usable stereo view(s), need at least " +
         std::to_string(options.min_views) + " (" + std::to_string(given) +
         " pair(s) given; see the rejected views' reasons)";
}

// 2. Every view, reported in input order; false when interrupted or too few pairs are usable.
bool detectViews(const std::vector<StereoImages>& views, const BoardSpec& board,
                 const CalibrationOptions& options, const ProgressFn& progress,
                 const std::atomic<bool>* stop, std::vector<ViewReport>* reports, Detections* det,
                 std::string* why) {
  for (size_t i = 0; i < views.size(); ++i) {
    if (stopRequested(stop))
      return failWith(why, "interrupted after detecting the board in " + std::to_string(i) +
                               " of " + std::to_string(views.size()) + " pairs");
    const ViewReport rep = detectView(views[i], i, board, options, det);
    say(progress,
        "pair " + std::to_string(i + 1) + "/" + std::to_string(views.size()) + ": " +
            (rep.used ? std::to_string(rep.points) + " points" : "rejected, " + rep.reason));
    reports->push_back(rep);
  }
  if (det->pairs.empty()) {
    std::string reasons;
    for (const auto& r : *reports) reasons += "\n  " + r.left_name + ": " + r.reason;
    return failWith(why, "no board found in any of the " + std::to_string(views.size()) +
                             " pair(s) (" + board.describe() + ")" + reasons);
  }
  if (static_cast<int>(det->pairs.size()) < options.min_views)
    return failWith(why, tooFewViews(det->pairs.size(), views.size(), options));
  return true;
}

// Both cameras' intrinsics and their relative pose.
struct Calibration {
  cv::Mat K[2], D[2], R, T, E, F;
  cv::Mat sd_intrinsics[2];  // calibrateCamera's standard deviations (fx fy cx cy k1 k2 p1 p2 k3)
  double rms = 0.0;
  std::vector<double> view_rms;  // per used pair
};

// 3. One calibration of the pairs in use: mono intrinsics, then the joint stereo refinement.
bool calibrateOnce(const Detections& det, cv::Size size, const CalibrationOptions& options,
                   Calibration* c, CalibrationResult* result, std::string* why) {
  const int flags = modelFlags(options);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT + cv::TermCriteria::EPS, 100, 1e-7);
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img[2];
  for (const auto& p : det.pairs) {
    obj.push_back(p.object);
    img[0].push_back(p.left);
    img[1].push_back(p.right);
  }
  cv::Mat per_view;
  try {
    for (int k = 0; k < 2; ++k) {
      std::vector<cv::Mat> rv, tv;
      c->K[k] = cv::Mat();
      c->D[k] = cv::Mat();
      cv::Mat sd_extrinsics, mono_per_view;
      const double mono =
          cv::calibrateCamera(det.mono_obj[k], det.mono_img[k], size, c->K[k], c->D[k], rv, tv,
                              c->sd_intrinsics[k], sd_extrinsics, mono_per_view, flags, crit);
      (k == 0 ? result->rms_left_px : result->rms_right_px) = mono;
    }
    c->R = cv::Mat();
    c->T = cv::Mat();
    c->rms = cv::stereoCalibrate(obj, img[0], img[1], c->K[0], c->D[0], c->K[1], c->D[1], size,
                                 c->R, c->T, c->E, c->F, per_view,
                                 flags | cv::CALIB_USE_INTRINSIC_GUESS, crit);
  } catch (const cv::Exception& e) {
    return failWith(why, std::string("OpenCV calibration failed: ") + e.what());
  }
  if (!std::isfinite(c->rms)) return failWith(why, "calibration diverged (non-finite RMS)");
  c->view_rms.assign(det.pairs.size(), 0.0);
  for (size_t i = 0; i < det.pairs.size(); ++i) {
    const double a = per_view.at<double>(static_cast<int>(i), 0);
    const double b = per_view.at<double>(static_cast<int>(i), 1);
    c->view_rms[i] = std::sqrt(0.5 * (a * a + b * b));
    result->views[det.pair_view[i]].rms_px = c->view_rms[i];
  }
  return true;
}

// 3. The outlier pass: drops the pairs whose RMS exceeds outlier_factor times the median (and
// outlier_floor_px), marking their reports.
void dropOutliers(const std::vector<double>& view_rms, const CalibrationOptions& options,
                  const ProgressFn& progress, Detections* det, CalibrationResult* result) {
  std::vector<double> sorted = view_rms;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double limit =
      std::max(options.outlier_factor * sorted[sorted.size() / 2], options.outlier_floor_px);
  std::vector<PairPoints> kept;
  std::vector<size_t> kept_view;
  for (size_t i = 0; i < det->pairs.size(); ++i) {
    if (view_rms[i] <= limit) {
      kept.push_back(det->pairs[i]);
      kept_view.push_back(det->pair_view[i]);
      continue;
    }
    ViewReport& rep = result->views[det->pair_view[i]];
    rep.used = false;
    rep.reason = "outlier: reprojection RMS " + fixed(view_rms[i], 2) + " px above the limit " +
                 fixed(limit, 2) + " px";
    say(progress, "pair " + std::to_string(det->pair_view[i] + 1) + " rejected, " + rep.reason);
  }
  det->pairs = std::move(kept);
  det->pair_view = std::move(kept_view);
}

// 4. Epipolar check (as OpenCV's stereo_calib): the mean distance of the undistorted points to
// F's epipolar lines of their partners.
double epipolarError(const std::vector<PairPoints>& pairs, const Calibration& c) {
  double err = 0.0;
  size_t npoints = 0;
  for (const auto& p : pairs) {
    std::vector<cv::Point2f> und[2];
    std::vector<cv::Vec3f> lines[2];
    cv::undistortPoints(p.left, und[0], c.K[0], c.D[0], cv::noArray(), c.K[0]);
    cv::undistortPoints(p.right, und[1], c.K[1], c.D[1], cv::noArray(), c.K[1]);
    cv::computeCorrespondEpilines(und[0], 1, c.F, lines[0]);
    cv::computeCorrespondEpilines(und[1], 2, c.F, lines[1]);
    for (size_t j = 0; j < p.left.size(); ++j) {
      err +=
          std::abs(und[0][j].x * lines[1][j][0] + und[0][j].y * lines[1][j][1] + lines[1][j][2]) +
          std::abs(und[1][j].x * lines[0][j][0] + und[1][j].y * lines[0][j][1] + lines[0][j][2]);
    }
    npoints += p.left.size();
  }
  return npoints ? err / static_cast<double>(npoints) : 0.0;
}

// 5. Rectification: the full model with R1 R2 P1 P2 Q; false for a vertical or swapped rig.
bool rectifiedModel(const Calibration& c, cv::Size size, double alpha, StereoModel* m,
                    std::string* why) {
  m->K1 = c.K[0];
  m->D1 = c.D[0];
  m->K2 = c.K[1];
  m->D2 = c.D[1];
  m->R = c.R;
  m->T = c.T;
  m->image_size = size;
  try {
    cv::stereoRectify(c.K[0], c.D[0], c.K[1], c.D[1], size, c.R, c.T, m->R1, m->R2, m->P1, m->P2,
                      m->Q, cv::CALIB_ZERO_DISPARITY, alpha, size);
  } catch (const cv::Exception& e) {
    return failWith(why, std::string("OpenCV stereoRectify failed: ") + e.what());
  }
  const cv::Mat& T = c.T;
  // No distance between the cameras (the same images for both eyes): its direction is noise, so
  // this comes before the direction's checks.
  if (cv::norm(T) < kMinBaselineM)
    return failWith(why, "the calibrated baseline |T| = " + fixed(cv::norm(T), 6) +
                             " m: no distance between the cameras; are the left and right images "
                             "the same images?");
  if (std::abs(m->P2.at<double>(1, 3)) > std::abs(m->P2.at<double>(0, 3)))
    return failWith(why, "the cameras are stacked vertically (T = " + fixed(T.at<double>(0), 4) +
                             ", " + fixed(T.at<double>(1), 4) + ", " + fixed(T.at<double>(2), 4) +
                             "); nbv needs a horizontal rig");
  if (T.at<double>(0) > 0.0)
    return failWith(why, "the left camera is to the right of the right camera (T_x = " +
                             fixed(T.at<double>(0), 4) + " > 0): " + std::string(kSwapLeftRight));
  return true;
}

// 6. The fit's standard deviations in the rectified rig's terms (lib/doc/commands.md, "nbv
// calibrate"): the intrinsics' from calibrateCamera's stdDeviationsIntrinsics (the inverse of its
// Gauss-Newton normal matrix scaled by the residual variance), conservatively the larger
// relative deviation of the two eyes (not averaged down); the extrinsics' from the spread of the
// per-pair relative poses (each pair's board pose in each eye by solvePnP with the final
// intrinsics, R_i = R_R R_L^T, T_i = t_R - R_i t_L), the standard error of their mean: the sample
// standard deviation over the n pairs divided by sqrt(n), for |T_i| (baseline) and for the angles
// of R_i R^T about x (pitch: vertical misalignment) and y (yaw: horizontal), as px at f.
CalibrationUncertainty fitUncertainty(const std::vector<PairPoints>& pairs, const Calibration& c,
                                      const StereoRig& rect) {
  CalibrationFitDeviations d;
  auto sd = [&](int k, int i) {
    const cv::Mat& m = c.sd_intrinsics[k];
    return m.total() > static_cast<size_t>(i) ? m.at<double>(i) : 0.0;
  };
  for (int k = 0; k < 2; ++k)
    d.eyes[k] = {c.K[k].at<double>(0, 0),
                 c.K[k].at<double>(1, 1),
                 sd(k, 0),
                 sd(k, 1),
                 sd(k, 2),
                 sd(k, 3),
                 sd(k, 4)};
  std::vector<double> base, pitch, yaw;
  cv::Mat R;
  c.R.convertTo(R, CV_64F);
  for (const PairPoints& p : pairs) {
    cv::Mat rl, tl, rr, tr, Rl, Rr;
    if (!cv::solvePnP(p.object, p.left, c.K[0], c.D[0], rl, tl) ||
        !cv::solvePnP(p.object, p.right, c.K[1], c.D[1], rr, tr))
      continue;
    cv::Rodrigues(rl, Rl);
    cv::Rodrigues(rr, Rr);
    const cv::Mat Ri = Rr * Rl.t();
    const cv::Mat Ti = tr - Ri * tl;
    cv::Mat w;
    cv::Rodrigues(Ri * R.t(), w);
    base.push_back(cv::norm(Ti));
    pitch.push_back(w.at<double>(0));
    yaw.push_back(w.at<double>(1));
  }
  auto standardError = [](const std::vector<double>& v) {
    if (v.size() < 2) return 0.0;
    double mean = 0, ss = 0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double x : v) ss += (x - mean) * (x - mean);
    return std::sqrt(ss / static_cast<double>(v.size() - 1)) / std::sqrt(v.size());
  };
  d.baseline_m = cv::norm(c.T);
  d.sd_baseline_m = standardError(base);
  d.sd_pitch_rad = standardError(pitch);
  d.sd_yaw_rad = standardError(yaw);
  return calibrationUncertaintyOf(d, rect);
}

}  // namespace

std::optional<CalibrationResult> calibrateStereo(const std::vector<StereoImages>& views,
                                                 const BoardSpec& board,
                                                 const CalibrationOptions& options,
                                                 std::string* why, const ProgressFn& progress,
                                                 const std::atomic<bool>* stop) {
  auto fail = [&](const std::string& what) -> std::optional<CalibrationResult> {
    failWith(why, what);
    return std::nullopt;
  };
  std::string bad;
  if (!board.isValid(&bad)) return fail("board: " + bad);
  if (!options.isValid(&bad)) return fail("options: " + bad);
  if (views.empty()) return fail("no stereo pairs given");
  if (!checkImageSizes(views, why)) return std::nullopt;
  CalibrationResult result;
  const cv::Size size = views.front().left.size();
  result.image_size = size;
  Detections det;
  if (!detectViews(views, board, options, progress, stop, &result.views, &det, why))
    return std::nullopt;
  // 3. Calibration, then one outlier pass and a calibration without the outliers.
  Calibration cal;
  for (int pass = 0; pass < 2; ++pass) {
    if (stopRequested(stop)) return fail("interrupted during the calibration");
    if (!calibrateOnce(det, size, options, &cal, &result, why)) return std::nullopt;
    if (pass == 1 || options.outlier_factor <= 0.0) break;
    const size_t before = det.pairs.size();
    dropOutliers(cal.view_rms, options, progress, &det, &result);
    if (det.pairs.size() == before) break;
    if (static_cast<int>(det.pairs.size()) < options.min_views)
      return fail(tooFewViews(det.pairs.size(), views.size(), options));
  }
  result.views_used = static_cast<int>(det.pairs.size());
  result.rms_px = cal.rms;
  result.epipolar_px = epipolarError(det.pairs, cal);
  StereoModel m;
  if (!rectifiedModel(cal, size, options.rectify_alpha, &m, why)) return std::nullopt;
  RigFile& rf = result.rig;
  rf.rig = rigFromProjections(m.P1, m.P2, size);
  rf.model = m;
  rf.rms_px = cal.rms;
  if (!rf.rig.isValid(&bad)) return fail("calibrated rig is not valid: " + bad);
  rf.calibration_sd = fitUncertainty(det.pairs, cal, rf.rig);
  say(progress, "calibrated " + std::to_string(result.views_used) + " views, RMS " +
                    fixed(cal.rms, 3) + " px");
  return result;
}

std::string formatReport(const CalibrationResult& r) {
  std::ostringstream o;
  const auto& rig = r.rig.rig;
  int rejected = 0;
  for (const auto& v : r.views) rejected += v.used ? 0 : 1;
  o << "stereo calibration: " << r.views_used << " view(s) used, " << rejected
    << " rejected, image " << sizeText(r.image_size) << "\n";
  for (size_t i = 0; i < r.views.size(); ++i) {
    const auto& v = r.views[i];
    o << "  view " << std::setw(2) << i + 1 << "  " << v.left_name << " | " << v.right_name << ": ";
    if (v.used)
      o << "used, " << v.points << " points, RMS " << fixed(v.rms_px, 3) << " px\n";
    else
      o << "REJECTED: " << v.reason << "\n";
  }
  if (r.rig.calibration_sd) {
    const CalibrationUncertainty& u = *r.rig.calibration_sd;
    o << "standard deviations (rig file's calibration_sd): baseline "
      << fixed(100 * u.baseline_rel, 3) << " %, focal length " << fixed(100 * u.focal_rel, 3)
      << " %, principal point " << fixed(u.principal_point_px, 3) << " px, misalignment vertical "
      << fixed(u.vertical_misalignment_px, 3) << " px, horizontal "
      << fixed(u.horizontal_misalignment_px, 3) << " px, distortion at the corner "
      << fixed(u.residual_distortion_px, 3) << " px\n";
  }
  o << "RMS reprojection error: " << fixed(r.rms_px, 4) << " px (stereo), left "
    << fixed(r.rms_left_px, 4) << " px, right " << fixed(r.rms_right_px, 4) << " px (mono)\n";
  o << "mean epipolar error: " << fixed(r.epipolar_px, 4) << " px\n";
  o << "rectified: f = " << fixed(rig.focal_px, 3) << " px, cx = " << fixed(rig.cx, 3)
    << " px, cy = " << fixed(rig.cy, 3) << " px, b = " << fixed(rig.baseline_m, 6)
    << " (board units)\n";
  return o.str();
}

}  // namespace nbv::calib
