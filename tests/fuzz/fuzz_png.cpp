// libFuzzer harness: PNG images (readPng, then the conversion to 8-bit grey a sequence applies).
#include "fuzz_util.hpp"
#include "nbv/io/sequence.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  const auto img = nbv::readPng(nbv::fuzz::inputFile(data, size, "image.png"), &why);
  if (!img && why.find("image.png") == std::string::npos) std::abort();
  if (img) {
    std::string note;
    const auto grey = nbv::toGray8(*img, &note);
    if (grey && (grey->type() != CV_8UC1 || grey->size() != img->size())) std::abort();
  }
  return 0;
}
