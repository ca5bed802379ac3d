#include "nbv/io/detector_noise_file.hpp"

#include <fstream>
#include <opencv2/core.hpp>

#include "nbv/io/yaml_reader.hpp"

namespace nbv {

bool saveDetectorNoise(const std::string& path, const DetectorNoise& m,
                       const NoiseFileSection& report, std::string* why) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) {
      if (why) *why = path + ": cannot be written";
      return false;
    }
    fs.writeComment(
        "Detector noise model: u = pi(x) + mean_px + beta_k + c_k + w_k per eye; beta shared by "
        "both eyes, AR(1) (phi_bias, sigma_bias_px); c AR(1) per eye (phi, sigma_ar_px); w white "
        "(sigma_white_px). Pixels; one AR(1) step is step_image_px of the tag's image change "
        "(centre and scale of a tag of half size clock_half_size_m; 0: a frame).");
    fs << "sigma_bias_px" << m.sigma_bias_px << "phi_bias" << m.phi_bias << "step_image_px"
       << m.step_image_px << "clock_half_size_m" << m.clock_half_size_m;
    for (Eye e : kEyes) {
      const EyeNoise& n = m.eye(e);
      fs << toString(e) << "{"
         << "mean_px" << n.mean_px << "sigma_ar_px" << n.sigma_ar_px << "phi" << n.phi
         << "sigma_white_px" << n.sigma_white_px << "}";
    }
    if (report) {
      fs << "report"
         << "{";
      report(fs);
      fs << "}";
    }
    fs.release();
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": " + e.what();
    return false;
  }
  return true;
}

std::optional<DetectorNoise> loadDetectorNoise(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& m) -> std::optional<DetectorNoise> {
    if (why) *why = path + ": " + m;
    return std::nullopt;
  };
  if (!std::ifstream(path).good()) return fail("cannot be read");
  try {
    const auto y = readYamlFile(path, why, "noise file");
    if (!y) return std::nullopt;
    const YAML::Node& fs = y->root;
    DetectorNoise m;
    if (!yamlNumber(yamlChild(fs, "sigma_bias_px"), &m.sigma_bias_px))
      return fail("missing or non-numeric key sigma_bias_px");
    if (!yamlNumber(yamlChild(fs, "phi_bias"), &m.phi_bias))
      return fail("missing or non-numeric key phi_bias");
    // Optional (files written before the image clock): 0, a clock of frames.
    m.step_image_px = 0.0;
    for (const auto& [key, out] :
         {std::pair<const char*, double*>{"step_image_px", &m.step_image_px},
          {"clock_half_size_m", &m.clock_half_size_m}})
      if (yamlChild(fs, key).IsDefined() && !yamlNumber(fs[key], out))
        return fail(std::string("non-numeric key ") + key);
    for (Eye e : kEyes) {
      const std::string name = toString(e);
      const YAML::Node node = yamlChild(fs, name);
      if (!node.IsMap()) return fail("missing map " + name);
      EyeNoise& n = m.eye(e);
      const std::pair<const char*, double*> keys[] = {{"mean_px", &n.mean_px},
                                                      {"sigma_ar_px", &n.sigma_ar_px},
                                                      {"phi", &n.phi},
                                                      {"sigma_white_px", &n.sigma_white_px}};
      for (const auto& [key, out] : keys)
        if (!yamlNumber(yamlChild(node, key), out))
          return fail("missing or non-numeric key " + name + "." + key);
    }
    std::string bad;
    if (!m.isValid(&bad)) return fail(bad);
    return m;
  } catch (const std::exception& e) {
    return fail(std::string("not a valid noise file: ") + e.what());
  }
}

}  // namespace nbv
