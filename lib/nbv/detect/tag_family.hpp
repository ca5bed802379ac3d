// The AprilTag 3 C library's tag families wrapped once (RAII): the renderer draws their bitmaps,
// the detector decodes them and calib prints boards of them.
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

struct apriltag_family;

namespace nbv {

/// True for a family TagFamily::create() knows: tag36h11, tag36h10, tag25h9 or tag16h5.
bool isTagFamily(const std::string& name);
/// The known families, comma-separated: "tag36h11, tag36h10, tag25h9, tag16h5".
std::string tagFamilyList();

/// One of the classic square families (tag36h11, tag36h10, tag25h9, tag16h5), whose bitmaps have
/// a one-bit white border around a one-bit black one. Owns the C family and destroys it.
class TagFamily {
 public:
  /// nullptr + *why (why may be null) for a family other than the four above.
  static std::unique_ptr<TagFamily> create(const std::string& name, std::string* why);
  ~TagFamily();
  TagFamily(const TagFamily&) = delete;
  TagFamily& operator=(const TagFamily&) = delete;

  const std::string& name() const { return name_; }
  /// Number of codes: valid ids are 0..count()-1.
  int count() const;
  /// The bitmap of tag `id` (0 <= id < count()): CV_8UC1, square, 0 black / 255 white, one pixel
  /// per bit, the outer white ring included (10 x 10 for tag36h11).
  cv::Mat bitmap(int id) const;
  /// The C family, for apriltag_detector_add_family_bits; still owned by this object.
  apriltag_family* get() const { return family_; }

 private:
  TagFamily(std::string name, apriltag_family* family, void (*destroy)(apriltag_family*));
  std::string name_;
  apriltag_family* family_;
  void (*destroy_)(apriltag_family*);
};

}  // namespace nbv
