#include "nbv/io/kalibr_results.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>

#include "nbv/io/yaml_reader.hpp"

namespace nbv {
namespace {

constexpr std::size_t kMaxResultsBytes = 1u << 20;

/// A cursor over the text; every parse step fails with a message naming what it expected.
class Cursor {
 public:
  Cursor(const std::string& text, std::size_t from, std::size_t to)
      : text_(text), at_(from), end_(to) {}

  /// Moves past the next occurrence of `key`; false when there is none before the end.
  bool find(const std::string& key) {
    const std::size_t p = text_.find(key, at_);
    if (p == std::string::npos || p + key.size() > end_) return false;
    at_ = p + key.size();
    return true;
  }

  /// A numpy array "[a b c]" (commas allowed, over lines): its values; false when malformed.
  bool array(std::vector<double>* out) {
    skipSpace();
    if (at_ >= end_ || text_[at_] != '[') return false;
    ++at_;
    out->clear();
    while (true) {
      skipSpace();
      if (at_ < end_ && text_[at_] == ',') {
        ++at_;
        continue;
      }
      if (at_ >= end_) return false;
      if (text_[at_] == ']') {
        ++at_;
        return true;
      }
      const char* begin = text_.c_str() + at_;
      char* stop = nullptr;
      const double v = std::strtod(begin, &stop);
      if (stop == begin || !std::isfinite(v) || out->size() >= 64) return false;
      at_ += static_cast<std::size_t>(stop - begin);
      out->push_back(v);
    }
  }

  /// "[values] +- [deviations]", the deviations' count as the values' (q: 4 values, 3
  /// deviations: `deviations` given).
  bool valuesAndDeviations(std::vector<double>* v, std::vector<double>* sd,
                           std::size_t deviations = 0) {
    if (!array(v)) return false;
    skipSpace();
    if (text_.compare(at_, 2, "+-") != 0) return false;
    at_ += 2;
    if (!array(sd)) return false;
    if (sd->size() != (deviations ? deviations : v->size())) return false;
    for (double x : *sd)
      if (!(x >= 0.0)) return false;
    return true;
  }

 private:
  void skipSpace() {
    while (at_ < end_ && std::isspace(static_cast<unsigned char>(text_[at_]))) ++at_;
  }
  const std::string& text_;
  std::size_t at_, end_;
};

}  // namespace

bool isKalibrResults(const std::string& text) {
  std::size_t i = 0;
  while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
  return text.compare(i, 19, "Calibration results") == 0;
}

std::optional<CalibrationFitDeviations> parseKalibrResults(const std::string& text,
                                                           const std::string& name,
                                                           const std::vector<int>& cams,
                                                           std::string* why) {
  std::string local;
  if (!why) why = &local;
  const auto fail = [&](const std::string& what) -> std::optional<CalibrationFitDeviations> {
    *why = name + ": " + what;
    return std::nullopt;
  };
  if (!isKalibrResults(text))
    return fail("not a Kalibr results-cam.txt (its first line is not \"Calibration results\")");
  const int left = cams.size() == 2 ? cams[0] : 0, right = cams.size() == 2 ? cams[1] : 1;
  if (right != left + 1)
    return fail("Kalibr gives the baselines of consecutive cameras only (T_{i+1}_{i}): cameras " +
                std::to_string(left) + " and " + std::to_string(right) + " are not");
  // The camera blocks end where the next block (or the baselines, or the target) begins.
  const std::size_t targets = std::min(text.find("Target configuration"), text.size());
  CalibrationFitDeviations d;
  for (int e = 0; e < 2; ++e) {
    const int cam = e == 0 ? left : right;
    const std::string head = "cam" + std::to_string(cam) + " (";
    const std::size_t begin = text.find(head);
    if (begin == std::string::npos || begin > targets) return fail("no " + head + "...) block");
    std::size_t end = std::min(text.find("\ncam", begin + head.size()), text.find("baseline T_"));
    end = std::min({end, text.find("\tcam", begin + head.size()), targets});
    std::vector<double> v, sd;
    Cursor dist(text, begin, end), proj(text, begin, end);
    if (!dist.find("distortion:") || !dist.valuesAndDeviations(&v, &sd))
      return fail(head + "...): no readable 'distortion: [...] +- [...]'");
    CalibrationFitDeviations::Eye& eye = d.eyes[e];
    eye.sd_k1 = sd.empty() ? 0.0 : sd[0];
    if (!proj.find("projection:") || !proj.valuesAndDeviations(&v, &sd) || v.size() < 4)
      return fail(head + "...): no readable 'projection: [fu fv pu pv] +- [...]'");
    const std::size_t k = v.size() - 4;  // omni and double sphere lead with xi (and alpha)
    eye.fx = v[k];
    eye.fy = v[k + 1];
    eye.sd_fx = sd[k];
    eye.sd_fy = sd[k + 1];
    eye.sd_cx = sd[k + 2];
    eye.sd_cy = sd[k + 3];
    if (!(eye.fx > 0.0 && eye.fy > 0.0))
      return fail(head + "...): the focal lengths must be positive");
  }
  const std::string head = "baseline T_" + std::to_string(right) + "_" + std::to_string(left) + ":";
  const std::size_t begin = text.find(head);
  if (begin == std::string::npos || begin > targets) return fail("no '" + head + "' block");
  Cursor q(text, begin, targets), t(text, begin, targets);
  std::vector<double> v, sd;
  if (!q.find("q:") || !q.valuesAndDeviations(&v, &sd, 3) || v.size() != 4)
    return fail(head + " no readable 'q: [x y z w] +- [3 deviations]'");
  d.sd_pitch_rad = sd[0];
  d.sd_yaw_rad = sd[1];
  if (!t.find("t:") || !t.valuesAndDeviations(&v, &sd) || v.size() != 3)
    return fail(head + " no readable 't: [x y z] +- [3 deviations]'");
  const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (!(norm > 0.0)) return fail(head + " the translation is zero");
  // The deviation of |t|: t's deviations along its direction.
  double var = 0.0;
  for (int i = 0; i < 3; ++i) var += (v[i] / norm) * (v[i] / norm) * sd[i] * sd[i];
  d.baseline_m = norm;
  d.sd_baseline_m = std::sqrt(var);
  return d;
}

std::optional<CalibrationUncertainty> loadKalibrResults(const std::string& path,
                                                        const StereoRig& rectified,
                                                        const std::vector<int>& cams,
                                                        std::string* why, std::string* warning) {
  const auto text = readBoundedText(path, kMaxResultsBytes, "Kalibr results file", why);
  if (!text) return std::nullopt;
  const auto d = parseKalibrResults(*text, path, cams, why);
  if (!d) return std::nullopt;
  if (warning && std::abs(d->baseline_m - rectified.baseline_m) > 0.01 * rectified.baseline_m)
    *warning = path + ": its baseline, " + std::to_string(d->baseline_m) + " m, is not the rig's " +
               std::to_string(rectified.baseline_m) + " m: the results of another calibration?";
  return calibrationUncertaintyOf(*d, rectified);
}

}  // namespace nbv
