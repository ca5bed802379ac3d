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
  namespace fs = std::filesystem;
  const std::string input(reinterpret_cast<const char*>(data), size);
  static const char* kFiles[] = {"trials/study.json", "trials/targets.csv", "trials/methods.csv",
                                 "trials/errors.csv", "trajectories.csv",   "snapshots.csv",
                                 "snapshot_sets.csv", "estimates.csv"};
  const fs::path slice = nbv::fuzz::scratchDir() / "slice", out = nbv::fuzz::scratchDir() / "out";
  std::error_code ec;
  fs::remove_all(slice, ec);
  fs::remove_all(out, ec);
  fs::create_directories(slice / "trials");
  std::size_t at = 0;
  for (const char* name : kFiles) {
    const std::size_t end = input.find("\n====\n", at);
    const std::string part = input.substr(at, end == std::string::npos ? end : end - at);
    nbv::fuzz::writeFile(slice / name, part);
    if (end == std::string::npos) break;
    at = end + 6;
  }
  fs::create_directories(out);
  std::string why;
  const bool ok = nbv::mergeStudies({slice.string()}, out.string(), &why);
  if (!ok && why.empty()) std::abort();
  if (ok && !fs::exists(out / "summary.json")) std::abort();
  return 0;
}
