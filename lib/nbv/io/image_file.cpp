#include "nbv/io/image_file.hpp"

#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "nbv/io/sequence.hpp"

namespace nbv {
namespace fs = std::filesystem;

namespace {

// The first bytes of a file (a JPEG's size may follow up to about 1 MB of EXIF segments).
constexpr std::size_t kHeadBytes = 1u << 20;

struct Bytes {
  std::vector<unsigned char> b;
  bool has(std::size_t at, std::size_t n) const { return at + n <= b.size(); }
  std::uint32_t be16(std::size_t at) const { return (std::uint32_t{b[at]} << 8) | b[at + 1]; }
  std::uint32_t le16(std::size_t at) const { return (std::uint32_t{b[at + 1]} << 8) | b[at]; }
  std::uint32_t be32(std::size_t at) const { return (be16(at) << 16) | be16(at + 2); }
  std::uint32_t le32(std::size_t at) const { return (le16(at + 2) << 16) | le16(at); }
};

bool jpegSize(const Bytes& d, long long* w, long long* h) {
  std::size_t at = 2;
  while (d.has(at, 4)) {
    if (d.b[at] != 0xFF) return false;
    const unsigned marker = d.b[at + 1];
    if (marker == 0xFF) {  // fill byte
      ++at;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      at += 2;
      continue;
    }
    if (marker == 0xD9 || marker == 0xDA) return false;  // end or scan before any frame header
    const std::uint32_t len = d.be16(at + 2);
    if (len < 2) return false;
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof) {
      if (!d.has(at + 4, 5)) return false;
      *h = d.be16(at + 5);
      *w = d.be16(at + 7);
      return true;
    }
    at += 2 + len;
  }
  return false;
}

bool tiffSize(const Bytes& d, long long* w, long long* h) {
  const bool le = d.b[0] == 'I';
  auto u16 = [&](std::size_t at) { return le ? d.le16(at) : d.be16(at); };
  auto u32 = [&](std::size_t at) { return le ? d.le32(at) : d.be32(at); };
  const std::size_t ifd = u32(4);
  if (!d.has(ifd, 2)) return false;
  const std::uint32_t n = u16(ifd);
  *w = *h = -1;
  for (std::uint32_t k = 0; k < n; ++k) {
    const std::size_t e = ifd + 2 + 12 * static_cast<std::size_t>(k);
    if (!d.has(e, 12)) return false;
    const std::uint32_t tag = u16(e), type = u16(e + 2);
    const long long v =
        type == 3 ? static_cast<long long>(u16(e + 8)) : static_cast<long long>(u32(e + 8));
    if (tag == 256) *w = v;
    if (tag == 257) *h = v;
  }
  return *w >= 0 && *h >= 0;
}

bool pnmSize(const Bytes& d, long long* w, long long* h) {
  std::size_t at = 2;
  long long v[2] = {-1, -1};
  for (long long& x : v) {
    while (at < d.b.size()) {  // white space and comments
      if (d.b[at] == '#')
        while (at < d.b.size() && d.b[at] != '\n') ++at;
      else if (std::isspace(d.b[at]))
        ++at;
      else
        break;
    }
    if (at >= d.b.size() || !std::isdigit(d.b[at])) return false;
    x = 0;
    while (at < d.b.size() && std::isdigit(d.b[at]) && x < (1LL << 40))
      x = 10 * x + (d.b[at++] - '0');
  }
  *w = v[0];
  *h = v[1];
  return true;
}

}  // namespace

std::optional<ImageHeader> readImageHeader(const std::string& path, std::string* why,
                                           long long max_pixels) {
  auto fail = [&](const std::string& what) -> std::optional<ImageHeader> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fail("is a folder, not an image");
  if (!fs::exists(path, ec)) return fail("no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in.good()) return fail("cannot open image");
  Bytes d;
  d.b.resize(kHeadBytes);
  in.read(reinterpret_cast<char*>(d.b.data()), static_cast<std::streamsize>(d.b.size()));
  d.b.resize(static_cast<std::size_t>(in.gcount()));
  if (d.b.empty()) return fail("empty file, not an image");
  ImageHeader h;
  long long w = -1, ht = -1;
  const auto& b = d.b;
  if (d.has(0, 8) && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') {
    std::string bad;
    const auto p = parsePngHeader(b.data(), b.size(), &bad);
    if (!p) return fail(bad);
    h.format = "PNG";
    w = p->width;
    ht = p->height;
  } else if (d.has(0, 3) && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) {
    h.format = "JPEG";
    if (!jpegSize(d, &w, &ht)) return fail("corrupt JPEG image (no frame header)");
  } else if (d.has(0, 26) && b[0] == 'B' && b[1] == 'M') {
    h.format = "BMP";
    w = static_cast<std::int32_t>(d.le32(18));
    ht = static_cast<std::int32_t>(d.le32(22));
    if (ht < 0) ht = -ht;
  } else if (d.has(0, 8) && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) ||
                             (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42))) {
    h.format = "TIFF";
    if (!tiffSize(d, &w, &ht)) return fail("corrupt TIFF image (no width and height in its IFD)");
  } else if (d.has(0, 3) && b[0] == 'P' && b[1] >= '1' && b[1] <= '6' && std::isspace(b[2])) {
    h.format = "PNM";
    if (!pnmSize(d, &w, &ht)) return fail("corrupt PNM image (no width and height)");
  } else {
    return fail("not an image nbv reads (PNG, JPEG, BMP, TIFF or PNM, told from the first bytes)");
  }
  if (w < 1 || ht < 1 || w > kMaxImageSide || ht > kMaxImageSide || w * ht > max_pixels)
    return fail(h.format + " image of " + std::to_string(w) + "x" + std::to_string(ht) +
                " px; nbv reads images of 1.." + std::to_string(kMaxImageSide) +
                " px per side and at most " + std::to_string(max_pixels) + " px (e.g. 4096x4096)");
  h.width = static_cast<int>(w);
  h.height = static_cast<int>(ht);
  return h;
}

std::optional<cv::Mat> readImage(const std::string& path, std::string* why, int flags,
                                 long long max_pixels) {
  const auto h = readImageHeader(path, why, max_pixels);
  if (!h) return std::nullopt;
  if (h->format == "PNG") return readPng(path, why, flags);
  cv::Mat img;
  try {
    img = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    if (why) *why = path + ": cannot read the " + h->format + " image: " + e.what();
    return std::nullopt;
  }
  if (img.empty()) {
    if (why) *why = path + ": corrupt " + h->format + " image (OpenCV cannot decode it)";
    return std::nullopt;
  }
  // (EXIF orientation may swap the sides; the pixel count is what the limit is about.)
  if (static_cast<long long>(img.cols) * img.rows > max_pixels) {
    if (why)
      *why = path + ": the " + h->format + " image decodes to " + std::to_string(img.cols) + "x" +
             std::to_string(img.rows) + " px, more than its header's " + std::to_string(h->width) +
             "x" + std::to_string(h->height);
    return std::nullopt;
  }
  return img;
}

}  // namespace nbv
