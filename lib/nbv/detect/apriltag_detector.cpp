#include "nbv/detect/apriltag_detector.hpp"

#include "nbv/detect/edge_fit.hpp"

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include <apriltag/apriltag.h>

#include "nbv/detect/tag_family.hpp"
#include "nbv/scene/scene.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace nbv {

void keepDetectorBuffersInTheHeap() {
#ifdef __GLIBC__
  mallopt(M_MMAP_THRESHOLD, 16 << 20);
  mallopt(M_TRIM_THRESHOLD, 32 << 20);
#endif
}

bool checkDetectableSize(int width, int height, double decimate, std::string* why) {
  std::ostringstream msg;
  if (!(decimate >= 1.0 && decimate <= kMaxDecimate))
    msg << "decimate must be in [1, " << kMaxDecimate << "], got " << decimate;
  else if (width <= 0 || height <= 0 || static_cast<long long>(width) * height > kMaxFramePixels)
    msg << "image " << width << "x" << height << " px is larger than the detector takes ("
        << kMaxFramePixels << " px per image, e.g. 4096x4096)";
  else if (std::min(width, height) < kMinDetectSide * decimate)
    msg << "image " << width << "x" << height << " px is below the detector's minimum of "
        << kMinDetectSide << " px per side after decimation by " << decimate;
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

double decodeTableBytes(const std::string& family, int max_hamming) {
  // The AprilTag library's quick-decode table: every code with up to max_hamming bits flipped,
  // in a hash table three times that size of 16-byte entries. The code length is the number
  // before the 'h' of the family's name (tag36h11: 36 bits).
  const std::size_t h = family.rfind('h');
  std::size_t start = h;
  while (start > 0 && std::isdigit(static_cast<unsigned char>(family[start - 1]))) --start;
  if (h == std::string::npos || start == h) return 0.0;
  const double bits = std::stod(family.substr(start, h - start));
  double variants = 1.0;
  if (max_hamming >= 1) variants += bits;
  if (max_hamming >= 2) variants += bits * (bits - 1.0) / 2.0;
  if (max_hamming >= 3) variants += bits * (bits - 1.0) * (bits - 2.0) / 6.0;
  return static_cast<double>(tagFamilyCodes(family)) * variants * 3.0 * 16.0;
}

bool DetectorOptions::isValid(std::string* why) const {
  std::ostringstream msg;
  std::string border_why;
  if (!isTagFamily(family))
    msg << "family '" << family << "' is not supported (" << tagFamilyList() << ")";
  else if (!checkTagBorder(family, border_bits, &border_why))
    msg << border_why;
  else if (!(decimate >= 1.0 && decimate <= kMaxDecimate))
    msg << "decimate must be in [1, " << kMaxDecimate << "], got " << decimate;
  else if (threads < 1)
    msg << "threads must be >= 1, got " << threads;
  else if (!(sharpening >= 0.0) || !std::isfinite(sharpening))
    msg << "sharpening must be >= 0, got " << sharpening;
  else if (!(blur_sigma >= 0.0) || !std::isfinite(blur_sigma))
    msg << "blur_sigma must be >= 0, got " << blur_sigma;
  else if (max_hamming < 0 || max_hamming > 2)
    msg << "max_hamming must be 0, 1 or 2, got " << max_hamming;
  else if (const double bytes = decodeTableBytes(family, max_hamming); bytes > kMaxDecodeTableBytes)
    msg << "max_hamming " << max_hamming << " with family " << family
        << " needs a decode table of about " << std::lround(bytes / (1 << 20)) << " MiB (nbv's "
        << "limit is " << (kMaxDecodeTableBytes >> 20) << " MiB); give max_hamming "
        << max_hamming - 1 << " or less with this family";
  else if (!(min_decision_margin >= 0.0) || !std::isfinite(min_decision_margin))
    msg << "min_decision_margin must be >= 0, got " << min_decision_margin;
  else if (!(min_border_px >= 0.0) || !std::isfinite(min_border_px))
    msg << "min_border_px must be >= 0, got " << min_border_px;
  else
    return true;
  if (why) *why = msg.str();
  return false;
}

struct AprilTagDetector::Impl {
  std::unique_ptr<TagFamily> family;  // declared first: destroyed after the detector
  apriltag_detector_t* td = nullptr;
  cv::Mat scratch;  // reused copy of the input when the library would write to it
  ~Impl() {
    if (td) apriltag_detector_destroy(td);  // does not free the family
  }
};

AprilTagDetector::AprilTagDetector(std::unique_ptr<Impl> impl, const DetectorOptions& options)
    : impl_(std::move(impl)), options_(options) {}

AprilTagDetector::~AprilTagDetector() = default;

std::unique_ptr<AprilTagDetector> AprilTagDetector::create(const DetectorOptions& o,
                                                           std::string* why) {
  std::string bad;
  if (!o.isValid(&bad)) {
    if (why) *why = "detector options: " + bad;
    return nullptr;
  }
  auto impl = std::make_unique<Impl>();
  impl->family = TagFamily::create(o.family, o.border_bits, nullptr);
  impl->td = apriltag_detector_create();
  if (!impl->family || !impl->td) {
    if (why)
      *why = "apriltag: cannot create the detector or family " + o.family + " (" +
             std::to_string(o.border_bits) + "-bit border)";
    return nullptr;
  }
  apriltag_detector_add_family_bits(impl->td, impl->family->get(), o.max_hamming);
  impl->td->quad_decimate = static_cast<float>(o.decimate);
  impl->td->quad_sigma = static_cast<float>(o.blur_sigma);
  impl->td->nthreads = o.threads;
  impl->td->refine_edges = o.refine_edges;
  impl->td->decode_sharpening = o.sharpening;
  impl->td->debug = false;
  return std::unique_ptr<AprilTagDetector>(new AprilTagDetector(std::move(impl), o));
}

std::vector<TagDetection> AprilTagDetector::detect(const cv::Mat& image) const {
  std::vector<TagDetection> out;
  if (image.empty() || image.depth() != CV_8U) return out;
  cv::Mat gray = image;
  if (image.channels() == 3)
    cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
  else if (image.channels() == 4)
    cv::cvtColor(image, gray, cv::COLOR_BGRA2GRAY);
  else if (image.channels() != 1)
    return out;
  if (!checkDetectableSize(gray.cols, gray.rows, options_.decimate)) return out;
  std::lock_guard<std::mutex> lock(mutex_);
  // apriltag_detector_detect() blurs its input IN PLACE when quad_sigma != 0 and quad_decimate
  // <= 1 (quad_im is then im_orig), so detecting twice on one image would not give the same
  // tags. In that case the library gets a reused private copy; otherwise a view on the caller's
  // pixels, which it only reads. Either way the view's stride comes from cv::Mat::step.
  const cv::Mat* src = &gray;
  if (options_.blur_sigma != 0.0 && options_.decimate <= 1.0) {
    gray.copyTo(impl_->scratch);
    src = &impl_->scratch;
  }
  image_u8_t view{src->cols, src->rows, static_cast<int32_t>(src->step[0]),
                  const_cast<uint8_t*>(src->ptr<uint8_t>(0))};
  zarray_t* dets = apriltag_detector_detect(impl_->td, &view);
  out.reserve(static_cast<std::size_t>(zarray_size(dets)));
  for (int i = 0; i < zarray_size(dets); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(dets, i, &d);
    // The library already uses the contract's convention (pixel i covers [i, i+1), centre at
    // i + 0.5): tests/render ground-truth tests check the detected centres against projected
    // true centres with no offset.
    TagDetection t;
    t.id = d->id;
    t.hamming = d->hamming;
    t.decision_margin = d->decision_margin;
    t.centre = cv::Point2d(d->c[0], d->c[1]);
    for (int k = 0; k < 4; ++k) t.corners[k] = cv::Point2d(d->p[k][0], d->p[k][1]);
    if (options_.fit_edges)
      fitTagEdges(gray, impl_->family->get()->width_at_border, &t.corners, &t.centre);
    out.push_back(t);
  }
  apriltag_detections_destroy(dets);
  return out;
}

}  // namespace nbv
