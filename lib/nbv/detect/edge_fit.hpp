// Sub-pixel fit of a detected tag's black square to the grey levels of the image.
//
// The AprilTag library places each edge of the square from 16 or more gradient samples taken at
// whole pixels (nearest-neighbour reads, a 0.25 px search step): on a 100 px tag its centre is
// off by about 0.05-0.1 px, and the error changes slowly as the view changes, so it does not
// average out over a run. This fit re-measures every edge from the grey levels themselves.
//
// Each edge k of the square (corners a = p_k, b = p_k+1, length L, outward normal n): at one arc
// length t per pixel along it (away from the corners; at most max_profiles_per_edge, evenly), the
// grey profile across the edge, I(s) for s in [-r, r] (bilinear reads, step ds), goes from the
// inside level I_in (the mean over its first quarter) to the outside level I_out (its last
// quarter). For a straight edge blurred by any symmetric point-spread function the edge's offset
// along n is the area
//
//   e = -r + integral_{-r}^{r} (I_out - I(s)) / (I_out - I_in) ds                          (E1)
//
// (exact for a step; the integral by the trapezoid rule). r is 0.6 of a bit of the square, at
// least 1.5 px and at most 4 px (the data bits inside and the tag's white border outside stay
// out of the profile). The points a + t d + e n are fitted with a line by total least squares;
// points beyond 3 robust sigmas (1.4826 x the median absolute residual, at least 0.05 px) are
// dropped and the line refitted. When a corner moved by more than r / 4, the profiles are taken
// again about the fitted lines (a second pass). The corners are the intersections of adjacent lines
// and the centre, the image of the square's centre under the homography, is the intersection of the
// diagonals:
//
//   p_k = l_{k-1} x l_k,   c = (p_0 x p_2) x (p_1 x p_3)   (homogeneous cross products)     (E2)
#pragma once

#include <array>
#include <opencv2/core.hpp>

namespace nbv {

struct EdgeFitOptions {
  double profile_step_px = 0.5;            ///< ds of (E1)
  double max_profile_half_width_px = 4.0;  ///< r of (E1) is 0.6 bit, within [1.5, this]
  /// Profiles per edge: one per pixel of its length (corners left out), at most this many.
  int max_profiles_per_edge = 48;
  /// A profile whose contrast |I_out - I_in| is below this many grey levels (or below a third of
  /// the edge's median contrast) is left out.
  double min_contrast = 12.0;
  /// The fit is refused (the library's corners kept) when a corner moves more than this far.
  double max_corner_shift_px = 1.5;
};

/// Refits the square whose corners (`corners`, the library's order, either winding) the detector
/// found in `gray` (8-bit, one channel), `bits_across` bits wide (the family's width_at_border).
/// On success writes the refitted corners and centre (E2) and returns true; returns false and
/// leaves both unchanged when the square is too small (a bit under 3 px), an edge has too few
/// usable profiles (under 8), or a corner would move more than max_corner_shift_px.
bool fitTagEdges(const cv::Mat& gray, double bits_across, std::array<cv::Point2d, 4>* corners,
                 cv::Point2d* centre, const EdgeFitOptions& options = {});

}  // namespace nbv
