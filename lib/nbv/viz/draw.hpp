// Drawing primitives shared by the plots, maps and annotated frames: sub-pixel anti-aliased
// (optionally dashed) polylines, markers, "nice" 1-2-5 tick steps and number formatting.
// Everything draws into CV_8UC3 images with OpenCV (LINE_AA, FONT_HERSHEY_SIMPLEX).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace nbv::viz {

/// Marker shapes for points (targets, estimates, camera positions).
enum class Marker { Cross, Plus, Circle, FilledCircle, Triangle, FilledTriangle, Square, Diamond };

/// Fixed colours (BGR) used across the figures.
namespace colors {
inline const cv::Scalar kBlack{0, 0, 0};
inline const cv::Scalar kWhite{255, 255, 255};
inline const cv::Scalar kGray{128, 128, 128};
inline const cv::Scalar kLightGray{225, 225, 225};
inline const cv::Scalar kRed{40, 40, 220};
inline const cv::Scalar kGreen{60, 170, 40};
inline const cv::Scalar kBlue{200, 110, 30};
inline const cv::Scalar kOrange{20, 140, 250};
inline const cv::Scalar kPurple{160, 60, 140};
/// The i-th colour of a qualitative palette (distinct, readable on white), cycling.
cv::Scalar palette(std::size_t i);
}  // namespace colors

/// Font used for every text: FONT_HERSHEY_SIMPLEX.
constexpr int kFont = 0;

/// Draws a polyline through pixel coordinates (sub-pixel precision, anti-aliased). A non-finite
/// coordinate breaks the line (gap). Dashed lines keep their dash phase across vertices; dash and
/// gap lengths scale with the thickness. Segments are clipped to the image before drawing, so
/// far-away points are safe.
void drawPolyline(cv::Mat& img, const std::vector<cv::Point2d>& pts, const cv::Scalar& color,
                  int thickness = 2, bool dashed = false);

/// One anti-aliased segment with sub-pixel end points, clipped to the image (no-op when outside).
void drawSegment(cv::Mat& img, cv::Point2d a, cv::Point2d b, const cv::Scalar& color,
                 int thickness = 1);

/// A marker of the given size (pixels, full width) centred at a sub-pixel position.
void drawMarker(cv::Mat& img, cv::Point2d centre, Marker marker, const cv::Scalar& color,
                int size_px = 10, int thickness = 2);

/// Text with its baseline-left corner at org, optionally on a filled box (padding pad_px).
/// Recorded with the active TextLayout.
void drawText(cv::Mat& img, const std::string& text, cv::Point org, double scale,
              const cv::Scalar& color, int thickness = 1, const cv::Scalar* box = nullptr,
              int pad_px = 3);

/// A text (or a boxed group of texts, e.g. a legend or an inset) placed on an image: its
/// rectangle in the pixels of the whole image it was drawn on.
struct TextBox {
  std::string text;
  cv::Rect rect;
  const void* image = nullptr;  ///< the image's pixel buffer (cv::Mat::datastart)
  cv::Size image_size;          ///< size of that whole image
  /// A grid label: an opaque box drawn over it later hides it (coverText), which is no overlap.
  bool background = false;
  /// Set by nameText (e.g. writePng: the file the image went to); image is then null.
  std::string file;
};

/// Records the rectangle of every text the drawing functions place on this thread while it
/// lives (layout tests check that no two intersect). Recorders nest: the innermost records.
class TextLayout {
 public:
  TextLayout();
  ~TextLayout();
  TextLayout(const TextLayout&) = delete;
  TextLayout& operator=(const TextLayout&) = delete;

  /// The boxes placed on img (an ROI counts as its whole image), in drawing order.
  std::vector<TextBox> on(const cv::Mat& img) const;
  std::vector<TextBox>& boxes() { return boxes_; }

 private:
  std::vector<TextBox> boxes_;
  TextLayout* previous_;
};

/// Records a rectangle (ROI-relative pixels of img) with the active TextLayout; no-op without one.
void recordText(const cv::Mat& img, const cv::Rect& rect, const std::string& text,
                bool background = false);
/// An opaque box now covers rect of img: the background boxes it intersects are hidden (dropped).
void coverText(const cv::Mat& img, const cv::Rect& rect);
/// After `from` was copied into `to` at offset: moves from's recorded boxes onto to.
void relocateText(const cv::Mat& from, const cv::Mat& to, cv::Point offset);

/// The boxes of img now belong to `name` (writePng: the file written) and no longer to its
/// buffer, which a later image may reuse.
void nameText(const cv::Mat& img, const std::string& name);

/// While alive, drawText records nothing on this thread: a legend records its frame once
/// instead of each row.
class TextGroup {
 public:
  TextGroup();
  ~TextGroup();
  TextGroup(const TextGroup&) = delete;
  TextGroup& operator=(const TextGroup&) = delete;
};

/// The rectangle drawText covers (with its box padding when boxed).
cv::Rect textRect(const std::string& text, cv::Point org, double scale, int thickness, int pad_px);

/// Size of a text line in pixels (width, height above the baseline) and the baseline below.
cv::Size textSize(const std::string& text, double scale, int thickness, int* baseline = nullptr);

/// Tick step for a span: the 1-2-5 number (1, 2 or 5 times a power of ten) closest to
/// span / target_ticks from above, so that span / step <= target_ticks. span > 0.
double niceStep(double span, int target_ticks);

/// Multiples of step in [lo, hi] (with a tolerance of step * 1e-9 at both ends).
std::vector<double> ticksIn(double lo, double hi, double step);

/// Formats a tick value with just enough decimals for the step (e.g. step 0.05 -> "0.35");
/// "0" for values within step * 1e-9 of zero; scientific notation for very large or small steps.
std::string formatTick(double value, double step);

/// Formats a length in metres with a unit that keeps the number readable: "2 m", "50 cm",
/// "5 mm", "0.5 mm", "20 um" (m from 1 m, cm from 1 cm, mm from 0.1 mm).
std::string formatLength(double metres);

}  // namespace nbv::viz
