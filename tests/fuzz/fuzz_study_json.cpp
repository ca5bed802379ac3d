// libFuzzer harness: the JSON readers of nbv's own outputs. The input is one JSON file, read by
// readStudyJson (bounded, any bytes) and then taken as the parameters of a point-study slice
// (trials/study.json, simulate --merge) and of a rendered-study slice (raw/study.json, study
// --merge), each beside data files holding only their headers: the parameters' checks (types,
// ranges, counts, the version) must refuse what they cannot use with a message naming the file,
// never throw, crash or allocate what a value claims.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "fuzz_util.hpp"
#include "nbv/study/point_study_report.hpp"
#include "nbv/study/rendered_study_report.hpp"

namespace {
namespace fs = std::filesystem;

/// A slice folder of `files` (name, content), emptied first.
fs::path slice(const char* name, std::initializer_list<std::pair<const char*, std::string>> files) {
  const fs::path dir = nbv::fuzz::scratchDir() / name;
  std::error_code ec;
  fs::remove_all(dir, ec);
  for (const auto& [file, text] : files) {
    fs::create_directories((dir / file).parent_path());
    nbv::fuzz::writeFile(dir / file, text);
  }
  return dir;
}

void merge(bool (*merger)(const std::vector<std::string>&, const std::string&, std::string*),
           const fs::path& dir) {
  const fs::path out = nbv::fuzz::scratchDir() / "out";
  std::error_code ec;
  fs::remove_all(out, ec);
  fs::create_directories(out);
  std::string why;
  if (!merger({dir.string()}, out.string(), &why) && why.empty()) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string path = nbv::fuzz::inputFile(data, size, "input.json");
  nlohmann::json j;
  std::string why;
  if (!nbv::readStudyJson(path, 1u << 20, "a fuzz input", &j, &why)) {
    if (why.empty()) std::abort();
    return 0;
  }
  (void)j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  merge(nbv::mergeStudies,
        slice("point", {{"trials/study.json", text},
                        {"trials/targets.csv", "trial,target,x,y\n"},
                        {"trials/methods.csv",
                         "trial,method,fusion,distance_m,final_error_m,out_of_view,min_g,"
                         "max_step_m,seconds,empty_set_recoveries\n"},
                        {"trials/errors.csv", "trial,method,fusion,grid_index,error_m\n"}}));
  merge(nbv::mergeRenderedStudies, slice("rendered", {{"raw/study.json", text},
                                                      {"raw/scenes.csv", "scene,target,id,x,y\n"},
                                                      {"timing.json", text}}));
  return 0;
}
