// Line plots (the paper's Fig. 4: mean localization error against distance travelled, one curve
// per motion plan): axes with 1-2-5 ticks and labels, axis labels, title and a legend box, drawn
// with OpenCV into a CV_8UC3 image on a white background.
#pragma once

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

namespace nbv::viz {

/// One curve. x and y are paired by index (the shorter length wins). A non-finite y (or x)
/// breaks the line: the points on either side are not joined. Isolated points are drawn as dots.
struct Series {
  std::string name;  ///< legend text; series with an empty name are left out of the legend
  std::vector<double> x, y;
  cv::Scalar color{0, 0, 0};  ///< BGR
  int thickness = 2;          ///< pixels
  bool dashed = false;
  /// A band filled between band_low and band_high (paired with x by index; e.g. the quartiles
  /// around a median), translucent in the series' colour under every line. Empty: none.
  std::vector<double> band_low{}, band_high{};
  double band_alpha = 0.18;  ///< opacity of the band, in [0, 1]
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 900, height = 600;  ///< output image size, pixels
  /// Axis limits in displayed units (after x_scale / y_scale). Missing limits come from the data,
  /// rounded outwards to a tick.
  std::optional<double> x_min, x_max, y_min, y_max;
  bool legend = true;
  /// Displayed value = data value * scale, e.g. y_scale = 100 shows metres as centimetres.
  double x_scale = 1, y_scale = 1;
  /// Logarithmic y axis: v = log10(y) maps linearly to the plot height, ticks and labels at the
  /// decades (unlabelled minor ticks at 2..9 when the axis spans at most 5 decades). Values
  /// <= 0 break the line like NaN. Limits (if given, > 0) are in displayed units; missing ones
  /// come from the data, rounded outwards to a decade.
  bool log_y = false;
};

/// Where the data land in the plot image. Pixel coordinates follow OpenCV drawing: integer
/// (u, v) is the centre of pixel column u, row v.
struct PlotTransform {
  cv::Rect area;                      ///< the plot area (inside the axes box), image pixels
  double x_min = 0, x_max = 1;        ///< displayed axis range
  double y_min = 0, y_max = 1;        ///< displayed axis range
  double x_scale = 1, y_scale = 1;    ///< data -> displayed units
  double x_step = 0.2, y_step = 0.2;  ///< tick spacing, displayed units (log_y: decades)
  bool log_y = false;                 ///< y_min, y_max > 0 then

  /// Image position of a data point (unscaled units, as stored in a Series). On a log axis a
  /// value <= 0 gives a NaN row.
  cv::Point2d toPixel(double x, double y) const;
  /// The labelled y ticks (displayed units), increasing.
  std::vector<double> yTicks() const;
  /// A y tick's label: formatTick, or on a log axis "0.01", "1", "100" (1e-4 ... 1e5) or "1e-6".
  std::string yTickLabel(double y) const;
};

/// The axis ranges, ticks and plot area linePlot uses for these series and options.
PlotTransform plotTransform(const std::vector<Series>& series, const PlotOptions& options);

/// Draws the plot. Never fails: empty series, a single point or all-NaN data give an empty set
/// of axes ([0, 1] by default). Sizes below 64 px are raised to 64 px. If transform is non-null it
/// receives the data-to-pixel mapping used.
cv::Mat linePlot(const std::vector<Series>& series, const PlotOptions& options,
                 PlotTransform* transform = nullptr);

}  // namespace nbv::viz
