// libFuzzer harness: the slices simulate --merge reads (mergeStudies: trials/study.json and the
// slice's CSV files). The input is the slice's files separated by lines "====": study.json,
// targets.csv, methods.csv, errors.csv, trajectories.csv, snapshots.csv, snapshot_sets.csv,
// estimates.csv. A refusal must name a file; an accepted slice must have been written whole.
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz_util.hpp"
#include "nbv/study/point_study_report.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::vector<std::string> kFiles{
      "trials/study.json", "trials/targets.csv", "trials/methods.csv", "trials/errors.csv",
      "trajectories.csv",  "snapshots.csv",      "snapshot_sets.csv",  "estimates.csv"};
  return nbv::fuzz::mergeParts(data, size, kFiles, nbv::mergeStudies);
}
