// A guard in front of OpenCV FileStorage for nbv's own YAML files (rig files, scenes, OpenCV
// stereo_calib output). OpenCV 4.6's YAML parser can loop forever or throw std::length_error on
// small malformed files (e.g. two documents, an empty key), so FileStorage never sees a file as
// it is: a small strict reader parses the YAML subset these files use (block maps and sequences,
// flow [ ] and { } that may span lines, plain or quoted scalars, tags such as !!opencv-matrix,
// comments, one document) with size and depth limits, and what FileStorage reads is a canonical
// re-emission of that tree. Anything outside the subset is an error naming file:line.
#pragma once

#include <opencv2/core.hpp>
#include <string>

namespace nbv {

/// Largest YAML file nbv reads (bytes).
constexpr std::size_t kMaxYamlBytes = 8u << 20;

/// Parses `text` (the content of `name`, used in messages) strictly and writes its canonical form
/// (OpenCV FileStorage YAML) to *canonical. Integers are rewritten without sign or leading zeros;
/// integers outside the range of int become reals (so a range check sees their value rather than
/// a wrapped one); scalars that are neither a number nor a plain name are double-quoted.
/// False with *why = "<name>:<line>: <problem>" when the text is outside the subset.
bool canonicalYaml(const std::string& text, const std::string& name, std::string* canonical,
                   std::string* why);

/// Reads the file `path` through canonicalYaml into *fs (opened for reading from memory).
/// False with *why naming the file (and line) when it cannot be read, is larger than
/// kMaxYamlBytes, is outside the subset or FileStorage still refuses it. Never throws.
bool openYamlFile(const std::string& path, cv::FileStorage* fs, std::string* why);

/// *out = v when v is an integer within [lo, hi]; false (and *out untouched) otherwise, so a
/// double from a file is never cast to int unchecked.
bool toIntChecked(double v, int lo, int hi, int* out);

}  // namespace nbv
