// Shared check of the layout tests: the text boxes a figure recorded (viz::TextLayout) lie inside
// their image and no two intersect.
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "nbv/viz/draw.hpp"

namespace nbv::viz {

inline std::string describe(const TextBox& b) {
  return "\"" + b.text + "\" at (" + std::to_string(b.rect.x) + ", " + std::to_string(b.rect.y) +
         ") " + std::to_string(b.rect.width) + "x" + std::to_string(b.rect.height);
}

/// Adds a failure naming the boxes for every box outside its image and every intersecting pair.
inline void expectTidyLayout(const std::vector<TextBox>& boxes, const std::string& what) {
  for (std::size_t i = 0; i < boxes.size(); ++i) {
    const cv::Rect image(0, 0, boxes[i].image_size.width, boxes[i].image_size.height);
    EXPECT_EQ(boxes[i].rect & image, boxes[i].rect)
        << what << ": " << describe(boxes[i]) << " leaves the " << image.width << "x"
        << image.height << " image";
    for (std::size_t j = i + 1; j < boxes.size(); ++j)
      EXPECT_EQ((boxes[i].rect & boxes[j].rect).area(), 0)
          << what << ": " << describe(boxes[i]) << " overlaps " << describe(boxes[j]);
  }
}

}  // namespace nbv::viz
