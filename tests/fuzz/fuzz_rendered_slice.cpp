// libFuzzer harness: the slices study --merge reads (mergeRenderedStudies: raw/study.json, the
// slice's raw CSV files and timing.json). The input is the slice's files separated by lines
// "====": raw/study.json, raw/scenes.csv, raw/runs.csv, raw/frames.csv, timing.json. A refusal
// must name a file; an accepted slice must have been written whole.
#include <filesystem>
#include <string>

#include "fuzz_util.hpp"
#include "nbv/study/rendered_study_report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> kFiles{"raw/study.json", "raw/scenes.csv", "raw/runs.csv",
                                               "raw/frames.csv", "timing.json"};
  return nbv::fuzz::mergeParts(data, size, kFiles, nbv::mergeRenderedStudies);
}
