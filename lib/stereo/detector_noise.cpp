#include "stereo/detector_noise.hpp"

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
  return m;
}

double DetectorNoise::sigmaTotal(int e) const {
  const EyeNoise& n = eye(e);
  return std::sqrt(sigma_bias_px * sigma_bias_px + n.sigma_ar_px * n.sigma_ar_px +
                   n.sigma_white_px * n.sigma_white_px);
}

bool DetectorNoise::isValid(std::string* why) const {
  std::ostringstream msg;
  for (int e = 0; e < 2 && msg.str().empty(); ++e) {
    const EyeNoise& n = eye(e);
    const char* name = e == 0 ? "left" : "right";
    if (!std::isfinite(n.mean_px) || !std::isfinite(n.sigma_ar_px) || !std::isfinite(n.phi) ||
        !std::isfinite(n.sigma_white_px))
      msg << name << " eye: every constant must be finite";
    else if (n.sigma_ar_px < 0.0 || n.sigma_white_px < 0.0)
      msg << name << " eye: standard deviations must be >= 0, got sigma_ar_px " << n.sigma_ar_px
          << ", sigma_white_px " << n.sigma_white_px;
    else if (!(n.phi >= 0.0 && n.phi < 1.0))
      msg << name << " eye: phi must be in [0, 1), got " << n.phi;
    else if (!(n.sigma_white_px > 0.0))
      msg << name << " eye: sigma_white_px must be > 0 (the fusion needs some white noise), got "
          << n.sigma_white_px;
  }
  if (msg.str().empty() && (!std::isfinite(sigma_bias_px) || sigma_bias_px < 0.0))
    msg << "sigma_bias_px must be finite and >= 0, got " << sigma_bias_px;
  if (msg.str().empty()) return true;
  if (why) *why = msg.str();
  return false;
}

std::vector<std::array<double, 2>> sampleNoiseSeries(const DetectorNoise& model, int n,
                                                     std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  const double beta = model.sigma_bias_px * g(rng);
  std::vector<std::array<double, 2>> out(static_cast<std::size_t>(std::max(n, 0)));
  double c[2] = {model.left.sigma_ar_px * g(rng), model.right.sigma_ar_px * g(rng)};
  for (std::size_t k = 0; k < out.size(); ++k)
    for (int e = 0; e < 2; ++e) {
      const EyeNoise& m = model.eye(e);
      // (N2) with g = 1.
      if (k > 0) c[e] = m.phi * c[e] + m.sigma_ar_px * std::sqrt(1.0 - m.phi * m.phi) * g(rng);
      out[k][static_cast<std::size_t>(e)] = m.mean_px + beta + c[e] + m.sigma_white_px * g(rng);
    }
  return out;
}

namespace {

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

// Pooled autocovariances gamma_0..2 of one eye over series of length >= 3, each with its own
// mean removed; also the cross-covariance with the other eye at lag 0.
struct Autocov {
  double g[3] = {0, 0, 0};
  double n[3] = {0, 0, 0};
  double value(int j) const { return n[j] > 0 ? g[j] / n[j] : 0.0; }
};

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
                      std::string* why, int min_bias_length, double min_white_px) {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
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
    if (s.size() >= 3) ++long_series;
  }
  if (long_series < 2) {
    std::ostringstream msg;
    msg << "too few residual series to fit the noise model: " << long_series
        << " of length >= 3, need 2";
    return fail(msg.str());
  }
  DetectorNoise m;
  Autocov ac[2];
  for (const auto& s : series) {
    if (s.size() < 3) continue;
    const std::vector<double>* r[2] = {&s.left, &s.right};
    for (int e = 0; e < 2; ++e) {
      const double me = mean(*r[e]);
      for (int j = 0; j < 3; ++j)
        for (std::size_t k = 0; k + static_cast<std::size_t>(j) < s.size(); ++k) {
          ac[e].g[j] += ((*r[e])[k] - me) * ((*r[e])[k + static_cast<std::size_t>(j)] - me);
          ac[e].n[j] += 1;
        }
    }
  }
  for (int e = 0; e < 2; ++e) {
    EyeNoise& en = m.eye(e);
    en.mean_px = sum[e] / n;
    const double g0 = ac[e].value(0), g1 = ac[e].value(1), g2 = ac[e].value(2);
    // (N3): phi = gamma_2 / gamma_1, s_c^2 = gamma_1 / phi, s_w^2 = gamma_0 - s_c^2.
    double phi = g1 > 0.0 ? std::clamp(g2 / g1, 0.0, 0.999) : 0.0;
    double var_c = phi > 0.0 ? std::min(g0, g1 / phi) : 0.0;
    if (!(var_c > 0.0)) {
      phi = 0.0;
      var_c = 0.0;
    }
    en.phi = phi;
    en.sigma_ar_px = std::sqrt(var_c);
    en.sigma_white_px = std::max(std::sqrt(std::max(g0 - var_c, 0.0)), min_white_px);
  }
  // (N4): the shared bias.
  double b2 = 0.0, v = 0.0;
  int nb = 0;
  const double mu = 0.5 * (m.left.mean_px + m.right.mean_px);
  for (const auto& s : series) {
    if (s.size() < static_cast<std::size_t>(std::max(min_bias_length, 2))) continue;
    const double beta = 0.5 * (mean(s.left) + mean(s.right)) - mu;
    b2 += beta * beta;
    double vs = 0.0;
    for (int e = 0; e < 2; ++e) {
      const EyeNoise& en = m.eye(e);
      vs += en.sigma_ar_px * en.sigma_ar_px * (1.0 + en.phi) / (1.0 - en.phi) +
            en.sigma_white_px * en.sigma_white_px;
    }
    v += 0.25 * vs / static_cast<double>(s.size());
    ++nb;
  }
  m.sigma_bias_px = nb > 0 ? std::sqrt(std::max(b2 / nb - v / nb, 0.0)) : 0.0;
  *model = m;
  return true;
}

}  // namespace nbv
