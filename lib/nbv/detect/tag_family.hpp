// The AprilTag 3 C library's tag families wrapped once (RAII): the renderer draws their bitmaps,
// the detector decodes them and calib prints boards of them. Any family can be given a wider
// black border (Kalibr's aprilgrid prints tag36h11 with a 2-bit border).
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <string>

struct apriltag_family;

namespace nbv {

/// True for a family the AprilTag library ships: tag36h11, tag36h10, tag25h9, tag16h5,
/// tagCircle21h7, tagCircle49h12, tagCustom48h12, tagStandard41h12 or tagStandard52h13.
bool isTagFamily(const std::string& name);
/// The known families, comma-separated: "tag36h11, tag36h10, ...".
std::string tagFamilyList();

/// Largest black border width, in bits, that TagFamily::create accepts.
constexpr int kMaxBorderBits = 2;

/// True when `family` (a known name) printed with a black border of `border_bits` bits can be
/// built: 1 (the library's own layout) for every family; 2 only for the classic square families
/// (tag36h11, tag36h10, tag25h9, tag16h5), whose black border is a ring just inside the outer
/// white one. Otherwise false and *why (may be null) names the values.
bool checkTagBorder(const std::string& family, int border_bits, std::string* why);

/// A tag family, optionally with a wider black border. Owns the C family and destroys it.
///
/// The border variant (border_bits b > 1) of a classic family is the stock family with every bit
/// position shifted by b - 1 and width_at_border and total_width grown by 2 (b - 1): the same
/// codes and data bits inside a b-bit black ring inside a 1-bit white one (tag36h11 with b = 2:
/// 12 x 12 cells, the black square 10 bits wide, Kalibr's aprilgrid tag). It must not be used on
/// stock tags: their quads then look like tags with a too thin border and decode to wrongly
/// sized, spurious detections.
class TagFamily {
 public:
  /// nullptr + *why (why may be null) for an unknown family or a border checkTagBorder refuses.
  static std::unique_ptr<TagFamily> create(const std::string& name, int border_bits,
                                           std::string* why);
  /// The stock family (border_bits 1).
  static std::unique_ptr<TagFamily> create(const std::string& name, std::string* why) {
    return create(name, 1, why);
  }
  ~TagFamily();
  TagFamily(const TagFamily&) = delete;
  TagFamily& operator=(const TagFamily&) = delete;

  /// The library's name of the family (without the border).
  const std::string& name() const { return name_; }
  int borderBits() const { return border_bits_; }
  /// e.g. "tag36h11" or "tag36h11 with a 2-bit border".
  std::string describe() const;
  /// Number of codes: valid ids are 0..count()-1.
  int count() const;
  /// Bits across the detected square (the library's tag size): 8 for tag36h11, 10 with b = 2.
  int widthAtBorder() const;
  /// Bits across the whole bitmap, the outer white ring included: 10 for tag36h11, 12 with b = 2.
  int totalWidth() const;
  /// The bitmap of tag `id` (0 <= id < count()): CV_8UC1, square, 0 black / 255 white, one pixel
  /// per bit, the outer white ring included (totalWidth() x totalWidth()).
  cv::Mat bitmap(int id) const;
  /// The C family, for apriltag_detector_add_family_bits; still owned by this object.
  apriltag_family* get() const { return family_; }

 private:
  TagFamily(std::string name, int border_bits, apriltag_family* family,
            void (*destroy)(apriltag_family*));
  std::string name_;
  int border_bits_;
  apriltag_family* family_;
  void (*destroy_)(apriltag_family*);
};

}  // namespace nbv
