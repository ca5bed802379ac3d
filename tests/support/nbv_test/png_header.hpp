// Hand-made PNG headers for the tests of the size checks: a signature and an IHDR chunk (and
// optionally an empty IEND), with no image data, so a reader that decodes them fails and one
// that checks the header first refuses or accepts them from the header alone.
#pragma once

#include <cstdint>
#include <string>

namespace nbv::test {

/// Signature + IHDR of a w x h PNG of this bit depth and colour type (CRC left 0: it is checked
/// only by a decoder), followed by an IEND chunk when `with_iend`.
inline std::string pngHeaderBytes(std::uint32_t w, std::uint32_t h, int depth, int colour,
                                  bool with_iend = false) {
  std::string png("\x89PNG\r\n\x1a\n", 8);
  auto be32 = [&](std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) png += static_cast<char>((v >> s) & 0xff);
  };
  be32(13);
  png += "IHDR";
  be32(w);
  be32(h);
  png += static_cast<char>(depth);
  png += static_cast<char>(colour);
  png += std::string(3, '\0');
  be32(0);
  if (with_iend) {
    be32(0);
    png += "IEND";
    be32(0xae426082u);
  }
  return png;
}

}  // namespace nbv::test
