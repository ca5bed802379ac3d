// A nbv-layout sequence copied into the ASL (EuRoC) layout, to test the reader on both layouts
// with the same frames.
#pragma once

#include <cstdint>
#include <string>

namespace nbv::test {

/// Options of writeAslCopy.
struct AslCopyOptions {
  std::int64_t start_ns = 1403636579763555584;  ///< first timestamp (a EuRoC-like clock)
  std::int64_t period_ns = 50000000;            ///< 20 Hz
};

/// Converts a nbv-layout sequence into the ASL layout under `asl_dir`: the images are copied
/// byte for byte to mav0/cam{0,1}/data/<t>.png with data.csv files, where frame k of the sorted
/// union of left and right frame numbers gets t = start_ns + k * period_ns (so a left without its
/// right stays unmatched). rig.yaml, targets.csv and noise.yaml (when there) are copied; poses.csv
/// is rewritten keyed by the ASL frame index k. Reading the copy therefore yields the same frames,
/// poses and rig; for a sequence numbered 0, 1, 2, ... also the same indices.
bool writeAslCopy(const std::string& seq_dir, const std::string& asl_dir, std::string* why,
                  const AslCopyOptions& options = {});

}  // namespace nbv::test
