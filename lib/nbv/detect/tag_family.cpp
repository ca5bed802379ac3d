#include "nbv/detect/tag_family.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagCircle21h7.h>
#include <apriltag/tagCircle49h12.h>
#include <apriltag/tagCustom48h12.h>
#include <apriltag/tagStandard41h12.h>
#include <apriltag/tagStandard52h13.h>

#include <cstdlib>
#include <cstring>
#include <utility>

namespace nbv {

namespace {

// The families the library ships, in the order tagFamilyList() names them.
struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*make)();
  void (*destroy)(apriltag_family_t*);
  bool classic;  // square, the black border a ring just inside the outer white one
};
constexpr FamilyEntry kFamilies[] = {
    {"tag36h11", tag36h11_create, tag36h11_destroy, true},
    {"tag36h10", tag36h10_create, tag36h10_destroy, true},
    {"tag25h9", tag25h9_create, tag25h9_destroy, true},
    {"tag16h5", tag16h5_create, tag16h5_destroy, true},
    {"tagCircle21h7", tagCircle21h7_create, tagCircle21h7_destroy, false},
    {"tagCircle49h12", tagCircle49h12_create, tagCircle49h12_destroy, false},
    {"tagCustom48h12", tagCustom48h12_create, tagCustom48h12_destroy, false},
    {"tagStandard41h12", tagStandard41h12_create, tagStandard41h12_destroy, false},
    {"tagStandard52h13", tagStandard52h13_create, tagStandard52h13_destroy, false}};

const FamilyEntry* findFamily(const std::string& name) {
  for (const FamilyEntry& e : kFamilies)
    if (name == e.name) return &e;
  return nullptr;
}

std::string classicList() {
  std::string out;
  for (const FamilyEntry& e : kFamilies)
    if (e.classic) out += (out.empty() ? "" : ", ") + std::string(e.name);
  return out;
}

// Frees a family built by withBorder (every array is its own, malloc'ed; impl is the detector's,
// which apriltag_detector_destroy already released).
void destroyBordered(apriltag_family_t* f) {
  if (!f) return;
  std::free(f->codes);
  std::free(f->bit_x);
  std::free(f->bit_y);
  std::free(f->name);
  std::free(f);
}

template <typename T>
T* copyArray(const T* src, std::size_t n) {
  T* dst = static_cast<T*>(std::malloc(n * sizeof(T)));
  if (dst) std::memcpy(dst, src, n * sizeof(T));
  return dst;
}

// The variant of `stock` with a black border `extra` bits wider (see TagFamily): bit positions
// shifted by `extra`, width_at_border and total_width grown by 2 * extra. nullptr when out of
// memory. `stock` is left unchanged (the caller destroys it).
apriltag_family_t* withBorder(const apriltag_family_t* stock, int extra) {
  auto* f = static_cast<apriltag_family_t*>(std::calloc(1, sizeof(apriltag_family_t)));
  if (!f) return nullptr;
  *f = *stock;
  f->impl = nullptr;
  f->codes = copyArray(stock->codes, stock->ncodes);
  f->bit_x = copyArray(stock->bit_x, stock->nbits);
  f->bit_y = copyArray(stock->bit_y, stock->nbits);
  const std::string name = std::string(stock->name) + "b" + std::to_string(extra + 1);
  f->name = copyArray(name.c_str(), name.size() + 1);
  if (!f->codes || !f->bit_x || !f->bit_y || !f->name) {
    destroyBordered(f);
    return nullptr;
  }
  for (uint32_t i = 0; i < f->nbits; ++i) {
    f->bit_x[i] += static_cast<uint32_t>(extra);
    f->bit_y[i] += static_cast<uint32_t>(extra);
  }
  f->width_at_border += 2 * extra;
  f->total_width += 2 * extra;
  return f;
}

}  // namespace

bool isTagFamily(const std::string& name) {
  return findFamily(name) != nullptr;
}

std::string tagFamilyList() {
  std::string out;
  for (const FamilyEntry& e : kFamilies) out += (out.empty() ? "" : ", ") + std::string(e.name);
  return out;
}

bool checkTagBorder(const std::string& family, int border_bits, std::string* why) {
  const FamilyEntry* entry = findFamily(family);
  std::string msg;
  if (!entry)
    msg = "unknown tag family '" + family + "' (supported: " + tagFamilyList() + ")";
  else if (border_bits < 1 || border_bits > kMaxBorderBits)
    msg = "the border must be 1 or " + std::to_string(kMaxBorderBits) + " bits, got " +
          std::to_string(border_bits);
  else if (border_bits > 1 && !entry->classic)
    msg = "a " + std::to_string(border_bits) + "-bit border needs a family whose black border " +
          "is its outer ring (" + classicList() + "), not " + family;
  else
    return true;
  if (why) *why = msg;
  return false;
}

std::unique_ptr<TagFamily> TagFamily::create(const std::string& name, int border_bits,
                                             std::string* why) {
  if (!checkTagBorder(name, border_bits, why)) return nullptr;
  const FamilyEntry* entry = findFamily(name);
  void (*destroy)(apriltag_family_t*) = entry->destroy;
  apriltag_family_t* family = entry->make();
  if (family && border_bits > 1) {
    apriltag_family_t* bordered = withBorder(family, border_bits - 1);
    entry->destroy(family);
    family = bordered;
    destroy = destroyBordered;
  }
  if (!family) {
    if (why) *why = "apriltag: cannot create the family " + name;
    return nullptr;
  }
  return std::unique_ptr<TagFamily>(new TagFamily(name, border_bits, family, destroy));
}

TagFamily::TagFamily(std::string name, int border_bits, apriltag_family* family,
                     void (*destroy)(apriltag_family*))
    : name_(std::move(name)), border_bits_(border_bits), family_(family), destroy_(destroy) {}

TagFamily::~TagFamily() {
  destroy_(family_);
}

std::string TagFamily::describe() const {
  return border_bits_ == 1 ? name_
                           : name_ + " with a " + std::to_string(border_bits_) + "-bit border";
}

int TagFamily::count() const {
  return static_cast<int>(family_->ncodes);
}

int TagFamily::widthAtBorder() const {
  return family_->width_at_border;
}

int TagFamily::totalWidth() const {
  return family_->total_width;
}

cv::Mat TagFamily::bitmap(int id) const {
  image_u8_t* im = apriltag_to_image(family_, static_cast<uint32_t>(id));
  const cv::Mat view(im->height, im->width, CV_8UC1, im->buf, static_cast<size_t>(im->stride));
  cv::Mat bits = view.clone();
  // image_u8_destroy() (the documented release) lives in libapriltag-utils, which the apriltag
  // pkg-config module does not link; its whole body is these two calls.
  std::free(im->buf);
  std::free(im);
  return bits;
}

}  // namespace nbv
