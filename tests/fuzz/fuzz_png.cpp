// libFuzzer harness: PNG images (the header parser alone, readPng, then the conversion to 8-bit
// grey a sequence applies).
#include "fuzz_util.hpp"
#include "nbv/io/sequence.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string why;
  // The header: a size it accepts is within the frame limit, and a decoded image matches it.
  const auto header = nbv::parsePngHeader(data, size, &why);
  if (header && (header->width < 1 || header->height < 1 ||
                 static_cast<long long>(header->width) * header->height > nbv::kMaxFramePixels ||
                 header->decodedBytes() > 8 * nbv::kMaxFramePixels))
    std::abort();
  const auto img = nbv::readPng(nbv::fuzz::inputFile(data, size, "image.png"), &why);
  if (!img && why.find("image.png") == std::string::npos) std::abort();
  if (img && (!header || img->cols != header->width || img->rows != header->height)) std::abort();
  if (img) {
    std::string note;
    const auto grey = nbv::toGray8(*img, &note);
    if (grey && (grey->type() != CV_8UC1 || grey->size() != img->size())) std::abort();
  }
  return 0;
}
