#include "option_checks.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>

#include "nbv/io/sequence.hpp"

namespace nbv::app {
namespace fs = std::filesystem;

const CLI::Validator kNonEmptyPath(
    [](std::string& value) {
      return value.empty() ? std::string("an empty path (give a file or folder name)")
                           : std::string();
    },
    "PATH");

namespace {
/// A bound as --help shows it: an integer without exponent (1000000, not 1e+06), otherwise the
/// shortest form that reads back as the same double (0.001, 1e-05).
std::string boundText(double v) {
  char buf[32];
  if (v == std::floor(v) && std::abs(v) < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int precision = 1; precision <= 17; ++precision) {
    std::snprintf(buf, sizeof buf, "%.*g", precision, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
}  // namespace

CLI::Validator inRange(double lo, double hi, bool lo_open) {
  const std::string text =
      std::string(lo_open ? "(" : "[") + boundText(lo) + ", " + boundText(hi) + "]";
  return CLI::Validator(
      [lo, hi, lo_open, text](std::string& value) {
        double v = 0.0;
        std::istringstream in(value);
        char rest = 0;
        const bool number = static_cast<bool>(in >> v) && !(in >> rest);
        if (number && std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi)
          return std::string();
        return "must be in " + text + ", got " + value;
      },
      "in " + text);
}

CLI::Validator inIntRange(long long lo, unsigned long long hi) {
  const std::string text = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  return CLI::Validator(
      [lo, hi, text](std::string& value) {
        const char* begin = value.data();
        const char* end = begin + value.size();
        // CLI11 then reads it with strtoll base 0: "010" would be 8, so a leading zero is refused.
        const std::size_t first_digit = !value.empty() && value[0] == '-' ? 1 : 0;
        if (value.size() > first_digit + 1 && value[first_digit] == '0')
          return "must be an integer in " + text + " (decimal, no leading zero), got " + value;
        bool ok = false;
        if (!value.empty() && value[0] == '-') {
          long long v = 0;
          const auto r = std::from_chars(begin, end, v);
          ok = r.ec == std::errc() && r.ptr == end && v >= lo;
        } else {
          unsigned long long v = 0;
          const auto r = std::from_chars(begin, end, v);
          ok = r.ec == std::errc() && r.ptr == end && v <= hi &&
               (lo <= 0 || v >= static_cast<unsigned long long>(lo));
        }
        return ok ? std::string() : "must be an integer in " + text + ", got " + value;
      },
      "in " + text);
}

bool parsePoseOption(const std::string& option, const std::string& text, Pose2* pose,
                     std::string* why) {
  std::stringstream ss(text);
  double v[3];
  char comma = 0;
  if (!(ss >> v[0] >> comma) || comma != ',' || !(ss >> v[1] >> comma) || comma != ',' ||
      !(ss >> v[2]) || !(ss >> std::ws).eof()) {
    *why = option + " must be x,y,theta (metres, metres, radians), got '" + text + "'";
    return false;
  }
  for (double x : v)
    if (!std::isfinite(x)) {
      *why = option + " values must be finite, got '" + text + "'";
      return false;
    }
  // The bounds of poses.csv: a pose 1e300 m away renders the background only.
  if (std::abs(v[0]) > kMaxCoordinateM || std::abs(v[1]) > kMaxCoordinateM ||
      std::abs(v[2]) > kMaxHeadingRad) {
    std::ostringstream msg;
    msg << option << ": |x| and |y| must be at most " << kMaxCoordinateM
        << " m and |theta| at most " << kMaxHeadingRad << " rad (the bounds of poses.csv), got '"
        << text << "'";
    *why = msg.str();
    return false;
  }
  pose->r = Vec2(v[0], v[1]);
  pose->theta = wrapAngle(v[2]);
  return true;
}

}  // namespace nbv::app
