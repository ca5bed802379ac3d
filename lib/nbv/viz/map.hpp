// Top-down map of the global frame (x east to the right, y north up, equal aspect): grid, true
// targets, fused estimates with their n-sigma ellipses, the camera with its common field of view,
// paths, a legend and a scale bar. The paper's Fig. 3 (trajectories and true targets) and, zoomed
// around one target, Fig. 5 (3-sigma ellipses every 750 observations).
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nbv/filter/target_estimate.hpp"
#include "nbv/geometry/pose2.hpp"
#include "nbv/stereo/stereo_rig.hpp"
#include "nbv/viz/draw.hpp"

namespace nbv::viz {

/// An axis-aligned rectangle of the global frame, metres.
struct Bounds {
  double x_min = -1, x_max = 1, y_min = -1, y_max = 1;

  double width() const { return x_max - x_min; }
  double height() const { return y_max - y_min; }
  Vec2 centre() const { return {0.5 * (x_min + x_max), 0.5 * (y_min + y_max)}; }
  bool contains(const Vec2& p) const {
    return p.x() >= x_min && p.x() <= x_max && p.y() >= y_min && p.y() <= y_max;
  }
  /// Grows the rectangle to contain p.
  void include(const Vec2& p);
  /// The rectangle grown by margin_m on every side.
  Bounds expanded(double margin_m) const;
  /// The rectangle grown by fraction * max(width, height) on every side.
  Bounds padded(double fraction) const;
};

/// Smallest rectangle holding the finite points, grown by margin_m on every side. An empty input
/// gives [-1, 1]^2; a zero-size extent is widened to 2 * margin_m, or to 1 m when margin_m is 0.
Bounds boundsOf(const std::vector<Vec2>& points, double margin_m);
/// Poses' positions, as above.
Bounds boundsOf(const std::vector<Pose2>& poses, double margin_m);
/// The axis-aligned box of the n_sigma ellipse of covariance cov around mean:
/// half-widths n_sigma sqrt(cov_xx), n_sigma sqrt(cov_yy).
Bounds ellipseBounds(const Vec2& mean, const Mat2& cov, double n_sigma);

/// One legend row: a line sample (solid or dashed) or a marker, and its label.
struct LegendEntry {
  std::string label;
  cv::Scalar color{0, 0, 0};
  bool is_line = true;  ///< line sample; otherwise the marker
  bool dashed = false;
  Marker marker = Marker::Cross;
  int thickness = 2;
};

enum class Corner { TopLeft, TopRight, BottomLeft, BottomRight };

class TopDownMap {
 public:
  /// A white map of width_px x height_px (each at least 16) showing at least `bounds`: the
  /// shorter side of the bounds is widened around its centre so that one metre has the same
  /// number of pixels on both axes. Degenerate bounds are widened to a 1e-9 m square.
  TopDownMap(const Bounds& bounds, int width_px, int height_px);

  cv::Mat& image() { return image_; }
  const cv::Mat& image() const { return image_; }
  /// The rectangle actually shown (the requested one widened to the image aspect).
  const Bounds& bounds() const { return bounds_; }
  double pixelsPerMetre() const { return ppm_; }

  /// Global frame -> image pixel position (OpenCV drawing convention: integer (u, v) is the
  /// centre of pixel column u, row v). u = (x - x_min) s, v = (y_max - y) s, s = pixelsPerMetre.
  cv::Point2d toPixel(const Vec2& p_G) const;
  /// Inverse of toPixel.
  Vec2 toWorld(const cv::Point2d& px) const;

  /// Light grid lines at a 1-2-5 spacing with coordinate labels (metres) along the edges and the
  /// axis names "x [m]" (bottom right) and "y [m]" (top left, below a title drawn before).
  void drawGrid();
  /// Ground truth: an x marker.
  void drawTrueTarget(const Vec2& p_G, const cv::Scalar& color, int size_px = 14);
  /// The n_sigma confidence ellipse of a 2-D Gaussian and a marker at the mean. With
  /// cov = V diag(l1, l2) V^T (eigen-decomposition), the ellipse is
  ///   mean + n_sigma (sqrt(l1) cos t v1 + sqrt(l2) sin t v2),  t in [0, 2 pi),
  /// i.e. its axes lie along the eigenvectors with semi-axes n_sigma sqrt(l_i). The ellipse is
  /// drawn as a polygon through 96 such points (sub-pixel, so tiny ellipses stay exact).
  /// Marker size 0 draws no marker.
  void drawEstimate(const Vec2& mean, const Mat2& cov, double n_sigma, const cv::Scalar& color,
                    Marker marker = Marker::Plus, int marker_px = 8, int thickness = 2);
  /// Every estimate of a target map (drawEstimate each), labelled with its id when label_ids.
  void drawEstimates(const std::map<int, TargetEstimate>& estimates, double n_sigma,
                     const cv::Scalar& color, bool label_ids = true);
  /// The camera at `pose` and the common field of view of the rig: the two edges of
  /// |x| < alpha (z - c) (eq. 12) from the apex (0, c) of the camera frame, c = rig.fovApexDepth(),
  /// half-angle atan(rig.alpha()), drawn to depth c + fov_length_m along the optical axis (the
  /// heading), with a light fill. The body is a dot with the baseline and a short heading tick.
  void drawCamera(const Pose2& pose, const StereoRig& rig, double fov_length_m,
                  const cv::Scalar& color);
  /// A closed polygon (e.g. a target's set of the cell fusion) through global-frame vertices.
  void drawPolygon(const std::vector<Vec2>& vertices, const cv::Scalar& color, bool dashed = false,
                   int thickness = 2);
  /// A polyline through the poses' positions (or the points).
  void drawPath(const std::vector<Pose2>& poses, const cv::Scalar& color, bool dashed = false,
                int thickness = 2);
  void drawPath(const std::vector<Vec2>& points, const cv::Scalar& color, bool dashed = false,
                int thickness = 2);
  void drawPoint(const Vec2& p_G, const cv::Scalar& color, Marker marker = Marker::FilledCircle,
                 int size_px = 8, int thickness = 2);
  /// The outline of a rectangle of the global frame (e.g. the zoomed area of Fig. 5 on Fig. 3).
  void drawBounds(const Bounds& b, const cv::Scalar& color, bool dashed = true, int thickness = 1);
  /// Text at a global position (baseline-left corner), offset by (dx, dy) pixels.
  void drawLabel(const Vec2& p_G, const std::string& text, const cv::Scalar& color, int dx = 10,
                 int dy = -10);
  /// A title centred at the top on a white box (covering what is under it). Call it before
  /// drawLegend: legends in the top corners then go below it.
  void drawTitle(const std::string& title);
  /// A boxed legend in a corner.
  void drawLegend(const std::vector<LegendEntry>& entries, Corner corner = Corner::TopRight);
  /// The corner where drawLegend(entries, corner) would cover the fewest drawn (darker than the
  /// grid) pixels: call it after drawing the data, before the legend.
  Corner emptiestCorner(const std::vector<LegendEntry>& entries) const;
  /// A scale bar of a 1-2-5 length near a fifth of the width, bottom left, labelled in m/cm/mm/um.
  void drawScaleBar();
  /// The top row of the scale bar's box (things placed above it stay clear of it).
  int scaleBarTop() const;
  /// A north arrow near the bottom-right corner (above the grid labels).
  void drawNorthArrow();

 private:
  struct LegendLayout {
    cv::Rect box;
    double fs = 0.5;
    int pad = 4, sample = 44, line_h = 0;
  };
  LegendLayout legendLayout(const std::vector<LegendEntry>& entries, Corner corner) const;
  double fontScale() const;

  Bounds bounds_;
  double ppm_ = 1.0;
  int top_reserved_ = 0;  ///< rows taken by the title
  cv::Mat image_;
};

/// One target of a zoomed inset: its set (may be empty), its estimate and n-sigma ellipse, the
/// truth when known.
struct TargetInset {
  std::string label;
  std::vector<Vec2> set;
  Vec2 mean = Vec2::Zero();
  Mat2 cov = Mat2::Zero();
  std::optional<Vec2> truth;
};

/// Draws targets too small to see at the map's scale as zoomed square insets (inset_px wide,
/// their own scale bar) along the bottom of the map: each shows the set (dashed), the n_sigma
/// ellipse and the truth, framing all of them. Targets whose ellipse and set span at least
/// min_span_px on the map are left out. At most as many insets as fit in one row.
void drawZoomInsets(TopDownMap& map, const std::vector<TargetInset>& targets, double n_sigma,
                    const cv::Scalar& set_color, const cv::Scalar& ellipse_color,
                    int inset_px = 170, double min_span_px = 24.0);

}  // namespace nbv::viz
