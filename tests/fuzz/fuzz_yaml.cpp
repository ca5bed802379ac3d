// libFuzzer harness: the one YAML reader itself (parseYaml, with OpenCV's dialect normalized in
// front of yaml-cpp), in memory. Aborts when the normalization changes the number of lines, when
// a refusal does not name the input, or when a document it accepts is not a map.
#include <algorithm>
#include <cstdlib>
#include <string>

#include "fuzz_util.hpp"
#include "nbv/io/yaml_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string normal = nbv::normalizeOpenCvYaml(text);
  if (std::count(normal.begin(), normal.end(), '\n') != std::count(text.begin(), text.end(), '\n'))
    std::abort();
  std::string why;
  const auto y = nbv::parseYaml(text, "in.yaml", &why);
  if (!y && why.rfind("in.yaml", 0) != 0) std::abort();
  if (y && !y->root.IsMap()) std::abort();
  return 0;
}
