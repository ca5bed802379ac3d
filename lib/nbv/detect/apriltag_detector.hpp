// The AprilTag 3 C library wrapped once: RAII over apriltag_detector_t and its tag family.
#pragma once

#include <array>
#include <memory>
#include <mutex>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "nbv/stereo/stereo_rig.hpp"

namespace nbv {

/// Keeps the detector's per-call buffers in the heap (glibc; a no-op elsewhere): a process-wide
/// allocator setting for programs that detect frame after frame, called once at start-up by nbv
/// and its benchmarks. The AprilTag library allocates its working images and union-find arrays
/// afresh on every call (hundreds of KB per tracker window); glibc serves blocks over 128 KB
/// with mmap and unmaps them on free, so every frame page-faulted them in again. Blocks up to
/// 16 MB (a 4096x4096 grey image) now come from the heap, which keeps up to 32 MB free per
/// arena before returning memory to the system. Measured on the windowed
/// loop (bench_render_detect, BM_Loop): detection 4.3 -> 3.1 ms per 1024x768 image, the loop's
/// CPU per frame -15% (1024x768) and -6% (1920x1080).
void keepDetectorBuffersInTheHeap();

/// The documented --decimate range is [1, kMaxDecimate] (quad_decimate; 1 keeps full resolution).
constexpr double kMaxDecimate = 8.0;
/// Smallest image side the AprilTag library is given after decimation, px. Below it the library
/// reads outside its buffers (1x1 and 2x2 images, or --decimate 500, crashed it); a tag needs
/// about 10 px across to be decoded anyway.
constexpr int kMinDetectSide = 16;

/// True when a width x height image can be detected at this decimation: both sides at least
/// kMinDetectSide px after dividing by `decimate`, at most kMaxFramePixels pixels. Otherwise
/// *why says which limit the size breaks ("image 2x2 px is below the detector's minimum of
/// 16 px per side after decimation by 1").
bool checkDetectableSize(int width, int height, double decimate, std::string* why = nullptr);

/// Largest quick-decode table the detector builds (bytes): tagStandard52h13, tagCircle49h12 and
/// tagCustom48h12 at max_hamming 2 would need 2.4 to 3.9 GB; DetectorOptions::isValid refuses them.
constexpr long long kMaxDecodeTableBytes = 512LL << 20;
/// The approximate size (bytes) of the AprilTag library's decode table of `family` at
/// `max_hamming`: codes x variants within max_hamming bits x 3 (hash load) x 16 bytes.
double decodeTableBytes(const std::string& family, int max_hamming);

/// Detector parameters (defaults chosen for accuracy on full-resolution rectified images).
struct DetectorOptions {
  std::string family = "tag36h11";  ///< any family the AprilTag library ships (tag_family.hpp)
  /// Width of the tags' black border in bits: 1 as the library prints them, 2 for Kalibr's
  /// aprilgrid (classic families only). Never 2 on stock tags: it finds wrongly sized quads there.
  int border_bits = 1;
  double decimate = 1.0;     ///< quad_decimate in [1, kMaxDecimate]; 1 keeps full resolution
  int threads = 1;           ///< nthreads of the library's worker pool, >= 1
  bool refine_edges = true;  ///< snap quad edges to strong gradients
  /// Refit the black square's edges to the grey levels (edge_fit.hpp, E1-E2) after the library:
  /// sub-pixel edges from bilinear profiles instead of the library's whole-pixel gradient reads.
  bool fit_edges = true;
  double sharpening = 0.25;  ///< decode_sharpening, >= 0 (the library's default)
  /// quad_sigma: Gaussian blur before segmentation, >= 0. 0.8 (not the library default 0) was
  /// measured on the default scene: mean centre error 0.10 px instead of 0.15 px.
  double blur_sigma = 0.8;
  int max_hamming = 1;  ///< bits corrected when decoding, 0..2 (fewer false positives)
  /// Detections below this decision margin are rejected by associate() (reason low_margin).
  /// Clean rendered tags score well above 100; 30 still accepts real, slightly blurred tags.
  double min_decision_margin = 30.0;
  /// Detections with a corner closer than this to the image's edge are rejected by associate()
  /// (reason at_image_border): a tag cut by the edge is fitted to it and its centre freezes.
  double min_border_px = 2.0;

  /// True when every value is in range; otherwise *why names the offending option.
  bool isValid(std::string* why = nullptr) const;
};

/// One detected tag in the contract's pixel convention: column u right, row v down, pixel i
/// covers [i, i+1) (its centre is i + 0.5).
struct TagDetection {
  int id = -1;
  cv::Point2d centre;                  ///< image of the tag centre (the homography of (0, 0))
  std::array<cv::Point2d, 4> corners;  ///< the black square's corners, in the library's order
  double decision_margin = 0.0;
  int hamming = 0;
};

/// RAII wrapper. Ownership as apriltag.h states: the detector does not own the family, so this
/// object owns both, and destroys the detector before the family. Detections returned by the
/// library are copied and destroyed inside detect().
class AprilTagDetector {
 public:
  /// nullptr + *why for invalid options or an unknown family.
  static std::unique_ptr<AprilTagDetector> create(const DetectorOptions& options, std::string* why);
  ~AprilTagDetector();
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  /// Detects tags in an 8-bit image (CV_8UC1; 3- or 4-channel images are converted to gray).
  /// An image that checkDetectableSize refuses at this decimation gives no detections (the
  /// library is not called); callers check the size first to tell the user.
  /// The library's image view is built from cv::Mat::step, so ROIs work without a copy.
  /// Calls on one detector are serialized (the C detector keeps per-frame state).
  std::vector<TagDetection> detect(const cv::Mat& gray) const;

  const DetectorOptions& options() const { return options_; }

 private:
  struct Impl;
  AprilTagDetector(std::unique_ptr<Impl> impl, const DetectorOptions& options);
  std::unique_ptr<Impl> impl_;
  DetectorOptions options_;
  mutable std::mutex mutex_;
};

}  // namespace nbv
