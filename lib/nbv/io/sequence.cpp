#include "nbv/io/sequence.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <system_error>

#include "nbv/io/atomic_file.hpp"
#include "nbv/io/csv.hpp"
#include "nbv/io/foreign_rig.hpp"

namespace nbv {
namespace fs = std::filesystem;
namespace {

std::string join(const std::string& dir, const std::string& rel) {
  return (fs::path(dir) / rel).string();
}

std::string sizeText(const cv::Mat& m) {
  return std::to_string(m.cols) + "x" + std::to_string(m.rows);
}

bool allDigits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// Lists the frames of one camera folder of nbv's own layout: *.png files whose stem is a frame
// number. Other files (e.g. a writer's *.part temporaries) are ignored; a *.png whose name is not a
// frame number is skipped with a warning.
bool listDesignFolder(const std::string& dir, const std::string& sub,
                      std::map<int, std::string>* frames, std::vector<std::string>* warnings,
                      std::string* why) {
  const fs::path folder = fs::path(dir) / sub;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    if (why) *why = folder.string() + ": missing folder (nbv's own layout needs left/ and right/)";
    return false;
  }
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec) || it->path().extension() != ".png") continue;
    const std::string stem = it->path().stem().string();
    const std::string rel = sub + "/" + it->path().filename().string();
    if (!allDigits(stem) || stem.size() > 9) {
      warnings->push_back(join(dir, rel) +
                          ": file name is not a frame number (expected e.g. 000042.png); skipped");
      continue;
    }
    const int index = std::stoi(stem);
    const auto [pos, inserted] = frames->emplace(index, rel);
    if (!inserted) {
      if (why)
        *why = join(dir, rel) + ": frame " + std::to_string(index) + " also stored as " +
               join(dir, pos->second);
      return false;
    }
  }
  if (ec) {
    if (why) *why = folder.string() + ": cannot list: " + ec.message();
    return false;
  }
  return true;
}

// data.csv of one ASL camera: "#timestamp [ns],filename" rows; '#' lines are comments.
bool readAslDataCsv(const std::string& dir, const std::string& cam,
                    std::map<std::int64_t, std::string>* frames, std::vector<std::string>* warnings,
                    std::string* why) {
  const std::string path = join(dir, "mav0/" + cam + "/data.csv");
  auto reader = csv::Reader::open(path, why);
  if (!reader) return false;
  csv::Row row;
  std::map<std::int64_t, int> line_of;
  while (reader->next(&row)) {
    if (!row.fields.empty() && !row.fields[0].empty() && row.fields[0][0] == '#') continue;
    if (row.fields.size() != 2) {
      if (why)
        *why = path + ":" + std::to_string(row.line) +
               ": expected 2 fields (timestamp [ns],filename), got " +
               std::to_string(row.fields.size());
      return false;
    }
    std::int64_t t = 0;
    if (!csv::parseInt64(row.fields[0], reader->at(row, 0), &t, why)) return false;
    if (t < 0) {
      if (why) *why = reader->at(row, 0).str() + ": negative timestamp " + row.fields[0];
      return false;
    }
    const std::string& name = row.fields[1];
    if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
        name.find('\\') != std::string::npos) {
      if (why) *why = reader->at(row, 1).str() + ": '" + name + "' is not a file name";
      return false;
    }
    if (line_of.count(t)) {
      if (why)
        *why = path + ":" + std::to_string(row.line) + ": timestamp " + row.fields[0] +
               " appears twice (first on line " + std::to_string(line_of[t]) + ")";
      return false;
    }
    line_of[t] = row.line;
    (*frames)[t] = "mav0/" + cam + "/data/" + name;
  }
  if (!reader->truncation().empty()) warnings->push_back(reader->truncation());
  return true;
}

// Header handling shared by poses.csv and targets.csv: a first row whose first field is not an
// integer must be exactly the expected header.
bool checkHeader(const csv::Reader& reader, const csv::Row& row,
                 const std::vector<std::string>& header, bool* is_header, std::string* why) {
  std::int64_t dummy = 0;
  *is_header = !csv::parseInt64(row.fields[0], reader.at(row, 0), &dummy, nullptr);
  if (*is_header && row.fields != header) {
    std::string expected;
    for (const auto& h : header) expected += (expected.empty() ? "" : ",") + h;
    if (why)
      *why = reader.path() + ":" + std::to_string(row.line) + ": expected the header '" + expected +
             "' or a data row";
    return false;
  }
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Small files

int PngHeader::channels() const {
  switch (colour_type) {
    case 0:
      return 1;
    case 2:
      return 3;
    case 3:
      return 3;
    case 4:
      return 2;
    default:
      return 4;
  }
}

long long PngHeader::decodedBytes() const {
  return static_cast<long long>(width) * height * channels() * (bit_depth == 16 ? 2 : 1);
}

std::optional<PngHeader> parsePngHeader(const unsigned char* b, std::size_t size,
                                        std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<PngHeader> {
    if (why) *why = what;
    return std::nullopt;
  };
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 || !std::equal(kSignature, kSignature + 8, b))
    return fail(size == 0 ? "empty file, not a PNG image" : "not a PNG image (bad signature)");
  // IHDR, the first chunk: length (4) 'IHDR' (4) width (4, big endian) height (4) bit depth (1)
  // colour type (1) compression, filter, interlace (1 each) CRC (4).
  if (size < 33 || std::string(b + 12, b + 16) != "IHDR")
    return fail("corrupt PNG image (no IHDR header chunk)");
  auto be32 = [&](std::size_t at) {
    return (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
           (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
  };
  const std::uint32_t width = be32(16), height = be32(20);
  const int depth = b[24], colour = b[25];
  const bool depth_ok =
      (colour == 0 && (depth == 1 || depth == 2 || depth == 4 || depth == 8 || depth == 16)) ||
      (colour == 3 && (depth == 1 || depth == 2 || depth == 4 || depth == 8)) ||
      ((colour == 2 || colour == 4 || colour == 6) && (depth == 8 || depth == 16));
  if (!depth_ok)
    return fail("corrupt PNG image (bit depth " + std::to_string(depth) + " with colour type " +
                std::to_string(colour) + " is not a PNG format)");
  if (width == 0 || height == 0 || width > static_cast<std::uint32_t>(kMaxImageSide) ||
      height > static_cast<std::uint32_t>(kMaxImageSide) ||
      static_cast<long long>(width) * height > kMaxFramePixels)
    return fail("PNG image of " + std::to_string(width) + "x" + std::to_string(height) +
                " px; nbv reads images of 1.." + std::to_string(kMaxImageSide) +
                " px per side and at most " + std::to_string(kMaxFramePixels) +
                " px (e.g. 4096x4096)");
  PngHeader h;
  h.width = static_cast<int>(width);
  h.height = static_cast<int>(height);
  h.bit_depth = depth;
  h.colour_type = colour;
  return h;
}

std::optional<PngHeader> readPngHeader(const std::string& path, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<PngHeader> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  std::error_code ec;
  if (fs::is_directory(path, ec)) return fail("is a folder, not an image");
  std::ifstream in(path, std::ios::binary);
  if (!in.good()) return fail("cannot open image");
  unsigned char head[33] = {};
  in.read(reinterpret_cast<char*>(head), sizeof head);
  std::string bad;
  auto h = parsePngHeader(head, static_cast<std::size_t>(in.gcount()), &bad);
  if (!h) return fail(bad);
  return h;
}

std::optional<cv::Mat> readPng(const std::string& path, std::string* why, int flags) {
  auto fail = [&](const std::string& what) -> std::optional<cv::Mat> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  // The header first (33 bytes): an oversized image is refused before the file is read.
  if (!readPngHeader(path, why)) return std::nullopt;
  std::ifstream in(path, std::ios::binary);
  if (!in.good()) return fail("cannot open image");
  std::vector<unsigned char> buf;
  try {
    buf.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  } catch (const std::exception& e) {
    return fail(std::string("cannot read image: ") + e.what());
  }
  std::string bad;
  if (!parsePngHeader(buf.data(), buf.size(), &bad)) return fail(bad);  // changed since
  // A complete PNG ends with the IEND chunk: 00 00 00 00 'I' 'E' 'N' 'D' + CRC (12 bytes).
  static const unsigned char kIend[8] = {0, 0, 0, 0, 'I', 'E', 'N', 'D'};
  const std::size_t tail = std::min<std::size_t>(buf.size(), 1024);
  const auto tail_begin = buf.end() - static_cast<std::ptrdiff_t>(tail);
  const auto iend = std::search(tail_begin, buf.end(), kIend, kIend + 8);
  if (iend == buf.end() || buf.end() - iend < 12)
    return fail("truncated PNG image (no IEND chunk at the end of its " +
                std::to_string(buf.size()) + " bytes)");
  cv::Mat img;
  try {
    img = cv::imdecode(buf, flags);
  } catch (const cv::Exception& e) {
    return fail(std::string("corrupt PNG image: ") + e.what());
  }
  if (img.empty()) return fail("corrupt PNG image (cannot decode)");
  return img;
}

std::optional<cv::Mat> toGray8(const cv::Mat& image, std::string* note) {
  note->clear();
  const int depth = image.depth(), channels = image.channels();
  if ((depth != CV_8U && depth != CV_16U) || channels < 1 || channels > 4) {
    *note = "unsupported pixel type (depth " + std::to_string(depth) + ", " +
            std::to_string(channels) + " channels)";
    return std::nullopt;
  }
  if (depth == CV_8U && channels == 1) return image;
  cv::Mat grey;
  if (channels == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else if (channels == 4)
    cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
  else if (channels == 2)
    cv::extractChannel(image, grey, 0);
  else
    grey = image;
  cv::Mat out;
  if (depth == CV_16U)
    grey.convertTo(out, CV_8U, 255.0 / 65535.0);
  else
    out = grey;
  *note = std::string(depth == CV_16U ? "16-bit " : "8-bit ") +
          (channels == 1   ? "grey"
           : channels == 2 ? "grey+alpha"
                           : "colour") +
          " converted to 8-bit grey";
  return out;
}

namespace {

// The rows of a keyed CSV file (poses.csv, targets.csv, times.csv): an optional header that must
// be exactly `header`, then rows of header.size() fields whose first is an integer key (unique;
// `key_name` names it in messages, e.g. "frame" or "target id"); parse(reader, row, value, why)
// reads the other fields. Sorted by key. A last row cut short is dropped and reported in
// *warnings (when not null).
template <typename Value, typename Parse>
std::optional<std::vector<std::pair<int, Value>>> readKeyedCsv(
    const std::string& path, const std::vector<std::string>& header, const std::string& key_name,
    bool non_negative, Parse parse, std::string* why, std::vector<std::string>* warnings) {
  auto reader = csv::Reader::open(path, why);
  if (!reader) return std::nullopt;
  std::vector<std::pair<int, Value>> out;
  std::map<int, int> line_of;
  csv::Row row;
  bool first = true;
  while (reader->next(&row)) {
    if (first) {
      first = false;
      bool is_header = false;
      if (!checkHeader(*reader, row, header, &is_header, why)) return std::nullopt;
      if (is_header) continue;
    }
    if (row.fields.size() != header.size()) {
      std::string names;
      for (const auto& h : header) names += (names.empty() ? "" : ",") + h;
      if (why)
        *why = path + ":" + std::to_string(row.line) + ": expected " +
               std::to_string(header.size()) + " fields (" + names + "), got " +
               std::to_string(row.fields.size());
      return std::nullopt;
    }
    int key = 0;
    Value value{};
    if (!csv::parseInt(row.fields[0], reader->at(row, 0, &header), &key, why) ||
        !parse(*reader, row, &value, why))
      return std::nullopt;
    if (non_negative && key < 0) {
      if (why)
        *why = reader->at(row, 0, &header).str() + ": negative " + key_name + " " + row.fields[0];
      return std::nullopt;
    }
    if (line_of.count(key)) {
      if (why)
        *why = path + ":" + std::to_string(row.line) + ": " + key_name + " " + std::to_string(key) +
               " appears twice (first on line " + std::to_string(line_of[key]) + ")";
      return std::nullopt;
    }
    line_of[key] = row.line;
    out.emplace_back(key, value);
  }
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  if (warnings && !reader->truncation().empty()) warnings->push_back(reader->truncation());
  return out;
}

}  // namespace

std::optional<std::vector<std::pair<int, Pose2>>> readPosesCsv(const std::string& path,
                                                               std::string* why,
                                                               std::vector<std::string>* warnings) {
  const std::vector<std::string> header{"frame", "x", "y", "theta"};
  return readKeyedCsv<Pose2>(
      path, header, "frame", true,
      [&](const csv::Reader& r, const csv::Row& row, Pose2* pose, std::string* w) {
        const double m = kMaxCoordinateM, a = kMaxHeadingRad;
        return csv::parseDoubleIn(row.fields[1], r.at(row, 1, &header), -m, m, "m", &pose->r.x(),
                                  w) &&
               csv::parseDoubleIn(row.fields[2], r.at(row, 2, &header), -m, m, "m", &pose->r.y(),
                                  w) &&
               csv::parseDoubleIn(row.fields[3], r.at(row, 3, &header), -a, a, "rad", &pose->theta,
                                  w);
      },
      why, warnings);
}

std::optional<std::vector<std::pair<int, Vec2>>> readTargetsCsv(
    const std::string& path, std::string* why, std::vector<std::string>* warnings) {
  const std::vector<std::string> header{"id", "x", "y"};
  return readKeyedCsv<Vec2>(
      path, header, "target id", false,
      [&](const csv::Reader& r, const csv::Row& row, Vec2* p, std::string* w) {
        const double m = kMaxCoordinateM;
        return csv::parseDoubleIn(row.fields[1], r.at(row, 1, &header), -m, m, "m", &p->x(), w) &&
               csv::parseDoubleIn(row.fields[2], r.at(row, 2, &header), -m, m, "m", &p->y(), w);
      },
      why, warnings);
}

std::optional<std::map<int, std::int64_t>> readTimesCsv(const std::string& path, std::string* why,
                                                        std::vector<std::string>* warnings) {
  const std::vector<std::string> header{"frame", "timestamp_ns"};
  const auto rows = readKeyedCsv<std::int64_t>(
      path, header, "frame", true,
      [&](const csv::Reader& r, const csv::Row& row, std::int64_t* t, std::string* w) {
        if (!csv::parseInt64(row.fields[1], r.at(row, 1, &header), t, w)) return false;
        if (*t >= 0) return true;
        if (w) *w = r.at(row, 1, &header).str() + ": a negative timestamp (" + row.fields[1] + ")";
        return false;
      },
      why, warnings);
  if (!rows) return std::nullopt;
  std::map<int, std::int64_t> times(rows->begin(), rows->end());
  // The frames' clock must run forward, as the ASL reader requires of data.csv.
  for (auto it = times.begin(), prev = it; it != times.end(); prev = it++)
    if (it != prev && it->second <= prev->second) {
      if (why)
        *why = path + ": frame " + std::to_string(it->first) + "'s timestamp " +
               std::to_string(it->second) + " is not after frame " + std::to_string(prev->first) +
               "'s " + std::to_string(prev->second) + " (timestamps must increase with the frames)";
      return std::nullopt;
    }
  return times;
}

bool writeTargetsCsv(const std::string& path, const std::vector<std::pair<int, Vec2>>& targets,
                     std::string* why) {
  auto w = csv::Writer::createAtomic(path, why);
  if (!w) return false;
  w->row({"id", "x", "y"});
  for (const auto& [id, p] : targets) w->field(id).field(p.x()).field(p.y()).endRow();
  return w->commit(why);
}

std::string frameFileName(int frame) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.png", frame);
  return buf;
}

// ---------------------------------------------------------------------------------------------
// SequenceReader

SequenceReader::~SequenceReader() = default;

bool SequenceReader::listDesign(std::string* why) {
  layout_ = SequenceLayout::Design;
  std::map<int, std::string> left, right;
  if (!listDesignFolder(dir_, "left", &left, &warnings_, why) ||
      !listDesignFolder(dir_, "right", &right, &warnings_, why))
    return false;
  std::map<int, Entry> entries;
  for (const auto& [i, rel] : left) entries[i].left = rel;
  for (const auto& [i, rel] : right) entries[i].right = rel;
  // Optional times.csv (frame,timestamp_ns): the frames' clock.
  std::map<int, std::int64_t> times;
  const std::string times_path = join(dir_, "times.csv");
  std::error_code ec;
  if (fs::exists(times_path, ec)) {
    auto t = readTimesCsv(times_path, why, &warnings_);
    if (!t) return false;
    times = std::move(*t);
  }
  for (auto& [i, e] : entries) {
    e.index = i;
    e.timestamp_s = i;
    const auto t = times.find(i);
    if (t != times.end()) {
      e.timestamp_ns = t->second;
      e.timestamp_s = static_cast<double>(t->second) * 1e-9;
    }
    entries_.push_back(e);
  }
  if (entries_.empty() && why)
    *why = dir_ + ": empty sequence (left/ and right/ hold no NNNNNN.png frames)";
  return !entries_.empty();
}

bool SequenceReader::listAsl(std::string* why) {
  layout_ = SequenceLayout::Asl;
  std::map<std::int64_t, std::string> left, right;
  if (!readAslDataCsv(dir_, "cam0", &left, &warnings_, why) ||
      !readAslDataCsv(dir_, "cam1", &right, &warnings_, why))
    return false;
  std::map<std::int64_t, Entry> entries;
  for (const auto& [t, rel] : left) entries[t].left = rel;
  for (const auto& [t, rel] : right) entries[t].right = rel;
  int k = 0;
  for (auto& [t, e] : entries) {
    e.index = k++;
    e.timestamp_s = static_cast<double>(t) * 1e-9;
    e.timestamp_ns = t;
    entries_.push_back(e);
  }
  if (entries_.empty() && why)
    *why = dir_ + ": empty sequence (mav0/cam0/data.csv and mav0/cam1/data.csv list no images)";
  return !entries_.empty();
}

bool SequenceReader::readSequenceRig(const std::string& rig_path, std::string* why) {
  // The rig: the given file (or pair, or folder); else SEQ/rig.yaml; else, for the ASL layout,
  // EuRoC's mav0/cam0/sensor.yaml and mav0/cam1/sensor.yaml. A format without an image size
  // (stereo_calib) takes the first image's.
  std::error_code ec;
  std::string rig_file = rig_path;
  if (rig_file.empty()) {
    rig_file = join(dir_, "rig.yaml");
    if (!fs::exists(rig_file, ec) && layout_ == SequenceLayout::Asl &&
        fs::exists(fs::path(dir_) / "mav0" / "cam0" / "sensor.yaml", ec) &&
        fs::exists(fs::path(dir_) / "mav0" / "cam1" / "sensor.yaml", ec))
      rig_file = join(dir_, "mav0");
  }
  RigReadOptions rig_options;
  rig_options.image_size = [this]() -> std::optional<cv::Size> {
    for (const Entry& e : entries_) {
      if (e.left.empty()) continue;
      const auto h = readPngHeader(join(dir_, e.left), nullptr);
      if (h) return cv::Size(h->width, h->height);
    }
    return std::nullopt;
  };
  auto rig = readRig(rig_file, rig_options, &rig_info_, why);
  if (!rig) {
    if (why && rig_path.empty() && layout_ == SequenceLayout::Asl && !fs::exists(rig_file, ec))
      *why += " (nor mav0/cam0/sensor.yaml + mav0/cam1/sensor.yaml)";
    return false;
  }
  rig_ = *rig;
  return true;
}

bool SequenceReader::readGroundTruth(std::string* why) {
  std::error_code ec;
  const std::string poses_path = join(dir_, "poses.csv");
  if (fs::exists(poses_path, ec)) {
    auto poses = readPosesCsv(poses_path, why, &warnings_);
    if (!poses) return false;
    poses_ = std::move(*poses);
    has_poses_ = true;
  }
  const std::string targets_path = join(dir_, "targets.csv");
  if (fs::exists(targets_path, ec)) {
    auto targets = readTargetsCsv(targets_path, why, &warnings_);
    if (!targets) return false;
    targets_ = std::move(*targets);
  }
  return true;
}

std::unique_ptr<SequenceReader> SequenceReader::open(const std::string& dir,
                                                     const std::string& rig_path,
                                                     std::string* why) {
  return open(dir, rig_path, BagOptions{}, why);
}

std::unique_ptr<SequenceReader> SequenceReader::open(const std::string& dir,
                                                     const std::string& rig_path,
                                                     const BagOptions& bag, std::string* why) {
  if (looksLikeRosBag(dir)) return openRosBag(dir, rig_path, bag, why);
  auto fail = [&](const std::string& what) -> std::unique_ptr<SequenceReader> {
    if (why) *why = what;
    return nullptr;
  };
  std::error_code ec;
  if (!fs::exists(dir, ec)) return fail(dir + ": no such sequence folder");
  if (!fs::is_directory(dir, ec)) return fail(dir + ": not a folder");
  std::unique_ptr<SequenceReader> seq(new SequenceReader());
  seq->dir_ = dir;
  const bool design =
      fs::exists(fs::path(dir) / "left", ec) || fs::exists(fs::path(dir) / "right", ec);
  const bool asl = fs::is_directory(fs::path(dir) / "mav0", ec);
  if (!design && !asl)
    return fail(dir +
                ": empty or unknown sequence folder (neither left/ and right/ nor "
                "mav0/cam0 and mav0/cam1)");
  if (!(design ? seq->listDesign(why) : seq->listAsl(why))) return nullptr;
  if (!seq->readSequenceRig(rig_path, why) || !seq->readGroundTruth(why)) return nullptr;
  return seq;
}

std::optional<Pose2> SequenceReader::poseOf(int index) const {
  const auto it = std::lower_bound(poses_.begin(), poses_.end(), index,
                                   [](const auto& p, int i) { return p.first < i; });
  if (it == poses_.end() || it->first != index) return std::nullopt;
  return it->second;
}

void SequenceReader::startFrame(const Entry& e, SequenceFrame* out) {
  out->index = e.index;
  out->name = e.left.empty() ? e.right : e.left;
  out->timestamp_s = e.timestamp_s;
  out->timestamp_ns = e.timestamp_ns;
  out->left.release();
  out->right.release();
  out->pose.reset();
  out->conversion.clear();
}

ReadStatus SequenceReader::next(SequenceFrame* out, std::string* why) {
  if (next_ >= entries_.size()) return ReadStatus::End;
  if (bag_) return nextFromBag(next_++, out, why);
  const Entry& e = entries_[next_++];
  startFrame(e, out);
  auto skip = [&](const std::string& what) {
    if (why) *why = what;
    return ReadStatus::Skipped;
  };
  if (e.left.empty() || e.right.empty()) {
    const bool has_left = !e.left.empty();
    const std::string present = join(dir_, has_left ? e.left : e.right);
    if (layout_ == SequenceLayout::Design)
      return skip(present + ": " + (has_left ? "left" : "right") + " frame without its " +
                  (has_left ? "right" : "left") + " frame " +
                  join(dir_, (has_left ? "right/" : "left/") + frameFileName(e.index)));
    return skip(present + ": " + (has_left ? "left" : "right") + " frame without a " +
                (has_left ? "right" : "left") + " frame of the same timestamp in " +
                join(dir_, has_left ? "mav0/cam1/data.csv" : "mav0/cam0/data.csv"));
  }
  const std::string lpath = join(dir_, e.left), rpath = join(dir_, e.right);
  // Sizes from the headers alone: a frame over the limit, unequal between the eyes or not the
  // rig's size is skipped before anything is decoded.
  const auto lh = readPngHeader(lpath, why);
  if (!lh) return ReadStatus::Skipped;
  const auto rh = readPngHeader(rpath, why);
  if (!rh) return ReadStatus::Skipped;
  auto headerSize = [](const PngHeader& h) {
    return std::to_string(h.width) + "x" + std::to_string(h.height);
  };
  if (lh->width != rh->width || lh->height != rh->height)
    return skip(lpath + " is " + headerSize(*lh) + " but " + rpath + " is " + headerSize(*rh));
  if (lh->width != rig_.rig.image_width || lh->height != rig_.rig.image_height)
    return skip(lpath + " is " + headerSize(*lh) + " but the rig says " +
                std::to_string(rig_.rig.image_width) + "x" + std::to_string(rig_.rig.image_height));
  auto left = readPng(lpath, why);
  if (!left) return ReadStatus::Skipped;
  auto right = readPng(rpath, why);
  if (!right) return ReadStatus::Skipped;
  if (left->size() != right->size())
    return skip(lpath + " is " + sizeText(*left) + " but " + rpath + " is " + sizeText(*right));
  if (left->cols != rig_.rig.image_width || left->rows != rig_.rig.image_height)
    return skip(lpath + " is " + sizeText(*left) + " but the rig says " +
                std::to_string(rig_.rig.image_width) + "x" + std::to_string(rig_.rig.image_height));
  if (left->type() != right->type())
    return skip(lpath + " and " + rpath + " have different pixel types (channels or depth)");
  std::string note, right_note;
  auto left8 = toGray8(*left, &note);
  if (!left8) return skip(lpath + ": " + note);
  auto right8 = toGray8(*right, &right_note);
  if (!right8) return skip(rpath + ": " + right_note);
  if (has_poses_) {
    out->pose = poseOf(e.index);
    if (!out->pose)
      return skip(join(dir_, "poses.csv") + ": no row for frame " + std::to_string(e.index) + " (" +
                  lpath + ")");
  } else {
    out->pose = Pose2{};
  }
  out->left = std::move(*left8);
  out->right = std::move(*right8);
  out->conversion = note;
  return ReadStatus::Ok;
}

// ---------------------------------------------------------------------------------------------
// SequenceWriter

struct SequenceWriter::Impl {
  std::unique_ptr<csv::Writer> poses;
};

SequenceWriter::~SequenceWriter() = default;

std::unique_ptr<SequenceWriter> SequenceWriter::create(
    const std::string& dir, const RigFile& rig, const std::vector<std::pair<int, Vec2>>* targets,
    std::string* why) {
  std::error_code ec;
  for (const char* sub : {"left", "right"}) {
    const fs::path folder = fs::path(dir) / sub;
    fs::create_directories(folder, ec);
    if (ec) {
      if (why) *why = folder.string() + ": cannot create folder: " + ec.message();
      return nullptr;
    }
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().extension() == ".png") {
        if (why) *why = folder.string() + ": already holds frames; refusing to mix two sequences";
        return nullptr;
      }
  }
  std::string bad;
  if (!rig.rig.isValid(&bad)) {
    if (why) *why = join(dir, "rig.yaml") + ": invalid rig: " + bad;
    return nullptr;
  }
  if (!saveRigFile(join(dir, "rig.yaml"), rig, why)) return nullptr;
  if (targets && !writeTargetsCsv(join(dir, "targets.csv"), *targets, why)) return nullptr;
  std::unique_ptr<SequenceWriter> w(new SequenceWriter());
  w->dir_ = dir;
  w->rig_ = rig.rig;
  w->impl_ = std::make_unique<Impl>();
  w->impl_->poses = csv::Writer::create(join(dir, "poses.csv"), false, why);
  if (!w->impl_->poses) return nullptr;
  w->impl_->poses->row({"frame", "x", "y", "theta"});
  if (!w->impl_->poses->flush(why)) return nullptr;
  return w;
}

bool SequenceWriter::write(int frame, const cv::Mat& left, const cv::Mat& right, const Pose2& pose,
                           std::string* why) {
  auto fail = [&](const std::string& what) {
    if (why) *why = dir_ + ": frame " + std::to_string(frame) + ": " + what;
    return false;
  };
  if (frame < 0 || frame > 999999) return fail("frame number outside 0..999999");
  if (frame <= last_frame_)
    return fail("frames must be strictly increasing (last was " + std::to_string(last_frame_) +
                ")");
  if (left.empty() || right.empty()) return fail("empty image");
  if (left.size() != right.size() || left.cols != rig_.image_width ||
      left.rows != rig_.image_height)
    return fail("images are " + sizeText(left) + " and " + sizeText(right) + ", the rig is " +
                std::to_string(rig_.image_width) + "x" + std::to_string(rig_.image_height));
  if (!std::isfinite(pose.r.x()) || !std::isfinite(pose.r.y()) || !std::isfinite(pose.theta))
    return fail("pose is not finite");
  for (const auto& [sub, img] : {std::pair<const char*, const cv::Mat*>{"left", &left},
                                 std::pair<const char*, const cv::Mat*>{"right", &right}}) {
    std::vector<unsigned char> buf;
    try {
      if (!cv::imencode(".png", *img, buf)) return fail(std::string(sub) + ": cannot encode PNG");
    } catch (const cv::Exception& e) {
      return fail(std::string(sub) + ": cannot encode PNG: " + e.what());
    }
    const std::string path = join(dir_, std::string(sub) + "/" + frameFileName(frame));
    std::string write_why;
    if (!writeFileAtomic(path, std::string(buf.begin(), buf.end()), &write_why))
      return fail(write_why);
  }
  impl_->poses->field(frame).field(pose.r.x()).field(pose.r.y()).field(pose.theta).endRow();
  if (!impl_->poses->flush(why)) return false;
  last_frame_ = frame;
  ++written_;
  return true;
}

// ---------------------------------------------------------------------------------------------
// ASL copy

}  // namespace nbv
