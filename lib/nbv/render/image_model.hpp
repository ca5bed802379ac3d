// The optics and sensor between a render and the detector (lib/doc/world.md, "Sensor"): residual
// radial distortion, defocus, exposure, shot and read noise, 8-bit quantization, applied to the
// pixels of windows or to a whole image with the same result per pixel (the noise is a
// counter-based hash of seed, frame, eye and pixel, no stream).
#pragma once

#include <cstdint>
#include <memory>
#include <opencv2/core.hpp>
#include <vector>

#include "nbv/sim/world.hpp"
#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Where each pixel of an image samples the render through the distortion: the offset of the
/// top-left render pixel from the pixel itself (|offset| <= 127 px, the distortion's limit keeps
/// it far below) and the bilinear weights of its right and lower neighbours in 1/256 (0 where the
/// neighbour falls outside the image, which replicates the border). 4 bytes per pixel: the loop
/// reads it for every pixel it models, and a table of floats cost twice the time.
struct WarpEntry {
  std::int8_t du = 0, dv = 0;
  std::uint8_t au = 0, av = 0;
};
struct WarpTable {
  int width = 0, height = 0;
  std::vector<WarpEntry> entries;  ///< row-major
};

/// One eye's image model: the sensor of the world and the distortion of the scene's draw around
/// the true rig's principal point and focal length. The image at pixel centre (u, v) shows the
/// render at c + (u - c)(1 + k1 r^2), r = |u - c| / f, sampled bilinearly.
struct ImageModel {
  SensorModel sensor;
  double k1 = 0;  ///< see the struct: the render seen at c + (u - c)(1 + k1 r^2)
  double focal_px = 1, cx = 0, cy = 0;
  std::uint64_t seed = 0;  ///< the noise's (WorldRealization::noise_seed)
  int eye = 0;             ///< 0 left, 1 right: each eye its own noise
  /// The distortion's sampling for images of one size (prepare()); without it, or for another
  /// size, each pixel's sampling is computed as the table would hold it (same pixels, slower).
  std::shared_ptr<const WarpTable> warp;

  /// Builds `warp` for images of width x height (nothing when k1 is 0).
  void prepare(int width, int height);

  /// Nothing to do: the render is the image (exposure 1, no noise, no blur, no distortion).
  bool isIdentity() const;
  /// The pixels around an output pixel whose render it reads: the distortion's largest
  /// displacement and the blur's radius, plus 2 for bilinear reads.
  int margin(int width, int height) const;
};

/// The image model of one eye of a scene's draw, prepared for the true rig's image size.
ImageModel imageModelOf(const World& world, const WorldRealization& realization, Eye eye);

/// Writes into *out (CV_8UC1 of render's size; pixels outside `rois` are 0, or every pixel when
/// `rois` is empty) the image model applied to `render` (CV_8UC1) at `frame`. A pixel's value
/// depends only on the render's pixels within margin() of it, so rendering the rois grown by
/// margin() gives the whole image's pixels inside them, bit for bit.
void applyImageModel(const ImageModel& model, std::uint64_t frame, const cv::Mat& render,
                     const std::vector<cv::Rect>& rois, cv::Mat* out);

}  // namespace nbv
