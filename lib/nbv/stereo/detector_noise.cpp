#include "nbv/stereo/detector_noise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace nbv {

double EyeNoise::sigmaVarying() const {
  return std::sqrt(sigma_ar_px * sigma_ar_px + sigma_white_px * sigma_white_px);
}

double EyeNoise::lag1Correlation() const {
  const double v = sigma_ar_px * sigma_ar_px + sigma_white_px * sigma_white_px;
  return v > 0.0 ? phi * sigma_ar_px * sigma_ar_px / v : 0.0;
}

DetectorNoise DetectorNoise::white(double sigma_px) {
  DetectorNoise m;
  m.left = m.right = EyeNoise{0.0, 0.0, 0.0, sigma_px};
  m.sigma_bias_px = 0.0;
  m.phi_bias = 0.0;
  return m;
}

DetectorNoise DetectorNoise::libraryEdges() {
  DetectorNoise m;
  m.left = EyeNoise{-0.0349, 0.0513, 0.798, 0.0050};
  m.right = EyeNoise{-0.0335, 0.0498, 0.787, 0.0050};
  m.sigma_bias_px = 0.0631;
  m.phi_bias = 0.9969;
  m.step_image_px = 0.0343;
  return m;
}

double DetectorNoise::sigmaTotal(Eye e) const {
  const EyeNoise& n = eye(e);
  return std::sqrt(sigma_bias_px * sigma_bias_px + n.sigma_ar_px * n.sigma_ar_px +
                   n.sigma_white_px * n.sigma_white_px);
}

double DetectorNoise::lag1Correlation(Eye e) const {
  const EyeNoise& n = eye(e);
  const double sb2 = sigma_bias_px * sigma_bias_px, sc2 = n.sigma_ar_px * n.sigma_ar_px;
  const double v = sb2 + sc2 + n.sigma_white_px * n.sigma_white_px;
  return v > 0.0 ? (sb2 * phi_bias + sc2 * n.phi) / v : 0.0;
}

bool DetectorNoise::isValid(std::string* why) const {
  std::ostringstream msg;
  for (Eye e : kEyes) {
    if (!msg.str().empty()) break;
    const EyeNoise& n = eye(e);
    const char* name = toString(e);
    if (!std::isfinite(n.mean_px) || !std::isfinite(n.sigma_ar_px) || !std::isfinite(n.phi) ||
        !std::isfinite(n.sigma_white_px))
      msg << name << " eye: every constant must be finite";
    else if (n.sigma_ar_px < 0.0 || n.sigma_white_px < 0.0)
      msg << name << " eye: standard deviations must be >= 0, got sigma_ar_px " << n.sigma_ar_px
          << ", sigma_white_px " << n.sigma_white_px;
    else if (std::abs(n.mean_px) > kMaxNoisePx || n.sigma_ar_px > kMaxNoisePx ||
             n.sigma_white_px > kMaxNoisePx)
      msg << name << " eye: mean_px, sigma_ar_px and sigma_white_px must be within " << kMaxNoisePx
          << " px (a detector error, not the image size), got mean_px " << n.mean_px
          << ", sigma_ar_px " << n.sigma_ar_px << ", sigma_white_px " << n.sigma_white_px;
    else if (!(n.phi >= 0.0 && n.phi < 1.0))
      msg << name << " eye: phi must be in [0, 1), got " << n.phi;
    else if (!(n.sigma_white_px > 0.0))
      msg << name << " eye: sigma_white_px must be > 0 (the fusion needs some white noise), got "
          << n.sigma_white_px;
  }
  if (msg.str().empty() &&
      (!std::isfinite(sigma_bias_px) || sigma_bias_px < 0.0 || sigma_bias_px > kMaxNoisePx))
    msg << "sigma_bias_px must be in [0, " << kMaxNoisePx << "] px, got " << sigma_bias_px;
  if (msg.str().empty() && !(phi_bias >= 0.0 && phi_bias <= 1.0))
    msg << "phi_bias must be in [0, 1], got " << phi_bias;
  if (msg.str().empty() &&
      (!std::isfinite(step_image_px) || step_image_px < 0.0 || step_image_px > kMaxNoisePx))
    msg << "step_image_px must be in [0, " << kMaxNoisePx << "] px, got " << step_image_px;
  if (msg.str().empty() && (!std::isfinite(clock_half_size_m) || clock_half_size_m < 0.0))
    msg << "clock_half_size_m must be finite and >= 0, got " << clock_half_size_m;
  if (msg.str().empty()) return true;
  if (why) *why = msg.str();
  return false;
}

std::vector<std::array<double, 2>> sampleNoiseSeries(const DetectorNoise& model, int n,
                                                     std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  double beta = model.sigma_bias_px * g(rng);
  const double pb = model.phi_bias;
  std::vector<std::array<double, 2>> out(static_cast<std::size_t>(std::max(n, 0)));
  double c[2] = {model.left.sigma_ar_px * g(rng), model.right.sigma_ar_px * g(rng)};
  for (std::size_t k = 0; k < out.size(); ++k) {
    // (N2) with g = 1.
    if (k > 0) beta = pb * beta + model.sigma_bias_px * std::sqrt(1.0 - pb * pb) * g(rng);
    for (Eye eye : kEyes) {
      const EyeNoise& m = model.eye(eye);
      const int e = eyeIndex(eye);
      // (N2) with g = 1.
      if (k > 0) c[e] = m.phi * c[e] + m.sigma_ar_px * std::sqrt(1.0 - m.phi * m.phi) * g(rng);
      out[k][static_cast<std::size_t>(e)] = m.mean_px + beta + c[e] + m.sigma_white_px * g(rng);
    }
  }
  return out;
}

namespace {

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// Pooled autocovariances gamma_0..2 of one eye over series of length >= 3.
struct Autocov {
  double g[3] = {0, 0, 0};
  double n[3] = {0, 0, 0};
  double value(int j) const { return n[j] > 0 ? g[j] / n[j] : 0.0; }
};

// Pooled autocovariances about mu of series of length >= 3: per eye at lags 0..2 (ac), and of
// the common mode (r_L + r_R) / 2 at every lag j from j1 to jmax (Gm[j]; 0 below j1).
void pooledAutocovariances(const std::vector<ResidualSeries>& series, const double mu[2],
                           std::size_t j1, std::size_t jmax, Autocov ac[2],
                           std::vector<double>* Gm) {
  std::vector<double> gm(jmax + 1, 0.0), nm(jmax + 1, 0.0);
  for (const auto& s : series) {
    if (s.size() < 3) continue;
    const std::vector<double>* r[2] = {&s.left, &s.right};
    for (int e = 0; e < 2; ++e)
      for (std::size_t j = 0; j < 3; ++j)
        for (std::size_t k = 0; k + j < s.size(); ++k) {
          ac[e].g[j] += ((*r[e])[k] - mu[e]) * ((*r[e])[k + j] - mu[e]);
          ac[e].n[j] += 1;
        }
    std::vector<double> c(s.size());
    for (std::size_t k = 0; k < s.size(); ++k)
      c[k] = 0.5 * (s.left[k] - mu[0] + s.right[k] - mu[1]);
    for (std::size_t j = j1; j <= jmax; ++j)
      for (std::size_t k = 0; k + j < s.size(); ++k) {
        gm[j] += c[k] * c[k + j];
        nm[j] += 1;
      }
  }
  Gm->assign(jmax + 1, 0.0);
  for (std::size_t j = 0; j <= jmax; ++j) (*Gm)[j] = nm[j] > 0 ? gm[j] / nm[j] : 0.0;
}

// (N5): the fast part of one eye from its autocovariances at lags 0..2 about its mean mu, the
// slow shared part (s_b^2, phi_b) removed.
void fitFastPart(const Autocov& ac, double mu, double sb2, double pb, double min_white_px,
                 EyeNoise* en) {
  en->mean_px = mu;
  const double g0 = ac.value(0) - sb2;
  const double g1 = ac.value(1) - sb2 * pb;
  const double g2 = ac.value(2) - sb2 * pb * pb;
  double phi = g1 > 0.0 ? std::clamp(g2 / g1, 0.0, 0.999) : 0.0;
  double var_c = phi > 0.0 ? std::min(std::max(g0, 0.0), g1 / phi) : 0.0;
  if (!(var_c > 0.0)) {
    phi = 0.0;
    var_c = 0.0;
  }
  en->phi = phi;
  en->sigma_ar_px = std::sqrt(var_c);
  en->sigma_white_px = std::max(std::sqrt(std::max(g0 - var_c, 0.0)), min_white_px);
}

}  // namespace

ResidualStats residualStats(const std::vector<ResidualSeries>& series) {
  ResidualStats st;
  EyeResidualStats* eyes[2] = {&st.left, &st.right};
  double sum[2] = {0, 0}, n = 0;
  for (const auto& s : series)
    for (std::size_t k = 0; k < s.size(); ++k) {
      sum[0] += s.left[k];
      sum[1] += s.right[k];
      n += 1;
    }
  double var[2] = {0, 0}, lag0[2] = {0, 0}, lag1[2] = {0, 0}, cross = 0;
  double pairs = 0;
  for (int e = 0; e < 2; ++e) {
    eyes[e]->samples = static_cast<std::size_t>(n);
    eyes[e]->mean_px = n > 0 ? sum[e] / n : std::numeric_limits<double>::quiet_NaN();
  }
  for (const auto& s : series) {
    const std::vector<double>* r[2] = {&s.left, &s.right};
    const double m[2] = {mean(s.left), mean(s.right)};
    for (int e = 0; e < 2; ++e)
      for (std::size_t k = 0; k < s.size(); ++k) {
        const double d = (*r[e])[k] - eyes[e]->mean_px;
        var[e] += d * d;
      }
    if (s.size() < 2) continue;
    st.series_bias_px.push_back(0.5 * (m[0] + m[1]));
    for (std::size_t k = 0; k < s.size(); ++k) {
      const double d0 = s.left[k] - m[0], d1 = s.right[k] - m[1];
      lag0[0] += d0 * d0;
      lag0[1] += d1 * d1;
      cross += d0 * d1;
      if (k + 1 < s.size()) {
        lag1[0] += d0 * (s.left[k + 1] - m[0]);
        lag1[1] += d1 * (s.right[k + 1] - m[1]);
        pairs += 1;
      }
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int e = 0; e < 2; ++e) {
    eyes[e]->sd_px = n > 1 ? std::sqrt(var[e] / (n - 1)) : nan;
    eyes[e]->lag1_correlation = pairs > 0 && lag0[e] > 0 ? lag1[e] / lag0[e] : nan;
  }
  st.eye_correlation = lag0[0] > 0 && lag0[1] > 0 ? cross / std::sqrt(lag0[0] * lag0[1]) : nan;
  return st;
}

bool fitDetectorNoise(const std::vector<ResidualSeries>& series, DetectorNoise* model,
                      std::string* why, const NoiseFitOptions& opt) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (opt.lag_short < 3 || opt.lag_long <= opt.lag_short)
    return fail("the fit's lags must satisfy 3 <= lag_short < lag_long");
  const std::size_t j1 = static_cast<std::size_t>(opt.lag_short);
  const std::size_t j2 = static_cast<std::size_t>(opt.lag_long);
  double sum[2] = {0, 0}, n = 0;
  int long_series = 0;
  for (const auto& s : series) {
    if (s.left.size() != s.right.size())
      return fail("a residual series has different lengths in the two eyes");
    for (std::size_t k = 0; k < s.size(); ++k) {
      if (!std::isfinite(s.left[k]) || !std::isfinite(s.right[k]))
        return fail("a residual is not finite");
      sum[0] += s.left[k];
      sum[1] += s.right[k];
      n += 1;
    }
    if (s.size() > j2) ++long_series;
  }
  if (long_series < 2) {
    std::ostringstream msg;
    msg << "too few residual series to fit the noise model: " << long_series << " of more than "
        << j2 << " consecutive frames, need 2";
    return fail(msg.str());
  }
  DetectorNoise m;
  m.step_image_px = 0.0;  // fitted per frame: a clock of frames (the caller may give another)
  const double mu[2] = {sum[0] / n, sum[1] / n};
  // The longest lag j2 may grow to: a third of the longest series, at most lag_longest.
  std::size_t longest = 0;
  for (const auto& s : series) longest = std::max(longest, s.size());
  const std::size_t jmax =
      std::max(j2, std::min(longest / 3, static_cast<std::size_t>(opt.lag_longest)));
  Autocov ac[2];
  std::vector<double> Gm;
  pooledAutocovariances(series, mu, j1, jmax, ac, &Gm);
  double sb2 = 0.0, pb = 0.0;
  for (int iter = 0; iter < 3; ++iter) {
    // (N4): the slow shared part from the long lags, the fast remainder removed.
    auto fastCommon = [&](double j) {
      double f = 0.0;
      for (Eye e : kEyes)
        f += 0.25 * m.eye(e).sigma_ar_px * m.eye(e).sigma_ar_px * std::pow(m.eye(e).phi, j);
      return f;
    };
    const double G1 = Gm[j1] - fastCommon(static_cast<double>(j1));
    // j2: the first lag from lag_long on where the slow part has fallen to half of G1 (or jmax),
    // so that the ratio of (N4) is well measured however slowly the shared error drifts.
    std::size_t jl = j2;
    while (jl < jmax && Gm[jl] - fastCommon(static_cast<double>(jl)) > 0.5 * G1) ++jl;
    const double G2 = Gm[jl] - fastCommon(static_cast<double>(jl));
    if (G1 > 0.0 && G2 > 0.0) {
      pb = std::min(std::pow(G2 / G1, 1.0 / static_cast<double>(jl - j1)), 1.0);
      sb2 = G1 / std::pow(pb, static_cast<double>(j1));
    } else {
      pb = 0.0;
      sb2 = 0.0;
    }
    // (N5): the fast part of each eye.
    for (Eye eye : kEyes)
      fitFastPart(ac[eyeIndex(eye)], mu[eyeIndex(eye)], sb2, pb, opt.min_white_px, &m.eye(eye));
    // The slow part cannot hold more than the whole variance.
    sb2 = std::min(sb2, 0.5 * (ac[0].value(0) + ac[1].value(0)));
  }
  m.sigma_bias_px = std::sqrt(sb2);
  m.phi_bias = pb;
  *model = m;
  return true;
}

}  // namespace nbv
