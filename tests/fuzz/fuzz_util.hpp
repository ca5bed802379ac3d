// Shared helpers of the libFuzzer harnesses: each harness writes its input to a private
// temporary file (or folder) and runs one nbv parser on it. A harness fails (aborts) only on a
// crash, a sanitizer report, a hang or an exception escaping the library; a parser refusing the
// input with a message is the expected outcome.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace nbv::fuzz {

/// A folder private to this process (created once, removed at exit).
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path d = std::filesystem::path(tmp && *tmp ? tmp : "/tmp") /
                              ("nbv-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratchDir(), ec);
    });
    return d;
  }();
  return dir;
}

inline void writeFile(const std::filesystem::path& path, const std::uint8_t* data,
                      std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

inline void writeFile(const std::filesystem::path& path, const std::string& text) {
  writeFile(path, reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
}

/// The input as a file `name` in the scratch folder; returns its path.
inline std::string inputFile(const std::uint8_t* data, std::size_t size, const char* name) {
  const auto path = scratchDir() / name;
  writeFile(path, data, size);
  return path.string();
}

/// Splits the input at the first occurrence of `sep` (a byte string); the part after it is
/// empty when `sep` does not occur.
inline void splitInput(const std::uint8_t* data, std::size_t size, const std::string& sep,
                       std::string* first, std::string* second) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  const std::size_t at = all.find(sep);
  *first = all.substr(0, at);
  *second = at == std::string::npos ? std::string() : all.substr(at + sep.size());
}

/// Writes the input's parts, separated by lines "====", as the files `names` of folder `dir`
/// (emptied first; a part missing at the end leaves its file out).
inline void writeParts(const std::uint8_t* data, std::size_t size, const std::filesystem::path& dir,
                       const std::vector<std::string>& names) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::size_t at = 0;
  for (const std::string& name : names) {
    const std::size_t end = input.find("\n====\n", at);
    const std::filesystem::path path = dir / name;
    std::filesystem::create_directories(path.parent_path());
    writeFile(path, input.substr(at, end == std::string::npos ? end : end - at));
    if (end == std::string::npos) break;
    at = end + 6;
  }
}

/// A merge harness: the input's parts as the files `names` of a slice folder, merged by `merger`
/// (mergeStudies, mergeRenderedStudies) into a fresh folder. Aborts when a refusal names nothing
/// or an accepted slice left no summary.json.
template <typename Merger>
int mergeParts(const std::uint8_t* data, std::size_t size, const std::vector<std::string>& names,
               Merger merger) {
  namespace fs = std::filesystem;
  const fs::path slice = scratchDir() / "slice", out = scratchDir() / "out";
  writeParts(data, size, slice, names);
  std::error_code ec;
  fs::remove_all(out, ec);
  fs::create_directories(out);
  std::string why;
  const bool ok = merger(std::vector<std::string>{slice.string()}, out.string(), &why);
  if (!ok && why.empty()) std::abort();
  if (ok && !fs::exists(out / "summary.json")) std::abort();
  return 0;
}

}  // namespace nbv::fuzz
