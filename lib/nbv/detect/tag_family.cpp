#include "nbv/detect/tag_family.hpp"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h10.h>
#include <apriltag/tag36h11.h>

#include <cstdlib>
#include <utility>

namespace nbv {

namespace {

// The supported families, in the order tagFamilyList() names them.
struct FamilyEntry {
  const char* name;
  apriltag_family_t* (*make)();
  void (*destroy)(apriltag_family_t*);
};
constexpr FamilyEntry kFamilies[] = {{"tag36h11", tag36h11_create, tag36h11_destroy},
                                     {"tag36h10", tag36h10_create, tag36h10_destroy},
                                     {"tag25h9", tag25h9_create, tag25h9_destroy},
                                     {"tag16h5", tag16h5_create, tag16h5_destroy}};

const FamilyEntry* findFamily(const std::string& name) {
  for (const FamilyEntry& e : kFamilies)
    if (name == e.name) return &e;
  return nullptr;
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

std::unique_ptr<TagFamily> TagFamily::create(const std::string& name, std::string* why) {
  const FamilyEntry* entry = findFamily(name);
  if (!entry) {
    if (why) *why = "unknown tag family '" + name + "' (supported: " + tagFamilyList() + ")";
    return nullptr;
  }
  void (*destroy)(apriltag_family_t*) = entry->destroy;
  apriltag_family_t* family = entry->make();
  if (!family) {
    if (why) *why = "apriltag: cannot create the family " + name;
    return nullptr;
  }
  return std::unique_ptr<TagFamily>(new TagFamily(name, family, destroy));
}

TagFamily::TagFamily(std::string name, apriltag_family* family, void (*destroy)(apriltag_family*))
    : name_(std::move(name)), family_(family), destroy_(destroy) {}

TagFamily::~TagFamily() {
  destroy_(family_);
}

int TagFamily::count() const {
  return static_cast<int>(family_->ncodes);
}

cv::Mat TagFamily::bitmap(int id) const {
  image_u8_t* im = apriltag_to_image(family_, id);
  const cv::Mat view(im->height, im->width, CV_8UC1, im->buf, static_cast<size_t>(im->stride));
  cv::Mat bits = view.clone();
  // image_u8_destroy() (the documented release) lives in libapriltag-utils, which the apriltag
  // pkg-config module does not link; its whole body is these two calls.
  std::free(im->buf);
  std::free(im);
  return bits;
}

}  // namespace nbv
