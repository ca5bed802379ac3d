#include "nbv/io/csv.hpp"

#include "nbv/io/atomic_file.hpp"

#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>

namespace nbv::csv {
namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

bool failValue(const std::string& text, const Location& where, const char* what, std::string* why) {
  if (why) {
    if (text.empty())
      *why = where.str() + ": empty value, expected " + what;
    else
      *why = where.str() + ": '" + text + "' is not " + what;
  }
  return false;
}

}  // namespace

std::vector<std::string> splitRow(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    if (comma == std::string::npos) {
      fields.push_back(trim(line.substr(start)));
      break;
    }
    fields.push_back(trim(line.substr(start, comma - start)));
    start = comma + 1;
  }
  return fields;
}

std::string Location::str() const {
  std::string s = file + ":" + std::to_string(line);
  if (column > 0) {
    s += ": column " + std::to_string(column);
    if (!name.empty()) s += " ('" + name + "')";
  }
  return s;
}

bool parseDouble(const std::string& text, const Location& where, double* out, std::string* why) {
  // std::from_chars accepts "nan" and "inf"; reject them (and anything not starting like a
  // number) before parsing. A leading '+' is not accepted by from_chars; allow it explicitly.
  const char* b = text.data();
  const char* e = text.data() + text.size();
  if (b != e && *b == '+') ++b;
  if (b == e || !(std::isdigit(static_cast<unsigned char>(*b)) || *b == '-' || *b == '.'))
    return failValue(text, where, "a finite number", why);
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (ec != std::errc() || ptr != e || !std::isfinite(v))
    return failValue(text, where, "a finite number", why);
  *out = v;
  return true;
}

bool parseDoubleIn(const std::string& text, const Location& where, double lo, double hi,
                   const std::string& unit, double* out, std::string* why) {
  double v = 0.0;
  if (!parseDouble(text, where, &v, why)) return false;
  if (v < lo || v > hi) {
    if (why) {
      std::ostringstream msg;
      msg << where.str() << ": " << text << " " << unit << " is outside the range [" << lo << ", "
          << hi << "] " << unit;
      *why = msg.str();
    }
    return false;
  }
  *out = v;
  return true;
}

bool parseInt64(const std::string& text, const Location& where, std::int64_t* out,
                std::string* why) {
  const char* b = text.data();
  const char* e = text.data() + text.size();
  if (b != e && *b == '+') ++b;
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(b, e, v);
  if (b == e || ec != std::errc() || ptr != e) return failValue(text, where, "an integer", why);
  *out = v;
  return true;
}

bool parseInt(const std::string& text, const Location& where, int* out, std::string* why) {
  std::int64_t v = 0;
  if (!parseInt64(text, where, &v, why)) return false;
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
    return failValue(text, where, "an integer in the range of int", why);
  *out = static_cast<int>(v);
  return true;
}

std::string formatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto [ptr, ec] = std::to_chars(buf, buf + sizeof buf, v);
  (void)ec;  // 64 characters always suffice for the shortest round-trip form of a double
  return std::string(buf, ptr);
}

std::unique_ptr<Reader> Reader::open(const std::string& path, std::string* why) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    if (why) *why = path + ": is a folder, not a CSV file";
    return nullptr;
  }
  std::ifstream in(path);
  if (!in.good()) {
    if (why) *why = path + ": cannot open";
    return nullptr;
  }
  return std::unique_ptr<Reader>(new Reader(path, std::move(in)));
}

bool Reader::next(Row* row) {
  std::string line;
  while (std::getline(in_, line)) {
    ++line_;
    if (line_ == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
    if (trim(line).empty()) continue;
    if (in_.eof()) {  // getline stopped at the end of the file, not at a '\n'
      truncation_ = path_ + ":" + std::to_string(line_) +
                    ": last row has no line end (file cut short?); dropped";
      return false;
    }
    row->line = line_;
    row->fields = splitRow(line);
    return true;
  }
  return false;
}

Location Reader::at(const Row& row, std::size_t column,
                    const std::vector<std::string>* header) const {
  Location loc;
  loc.file = path_;
  loc.line = row.line;
  loc.column = static_cast<int>(column) + 1;
  if (header && column < header->size()) loc.name = (*header)[column];
  return loc;
}

std::unique_ptr<Writer> Writer::create(const std::string& path, bool append, std::string* why) {
  if (!checkReplaceable(path, why)) return nullptr;
  std::ofstream out(path, append ? std::ios::app : std::ios::trunc);
  if (!out.good()) {
    if (why) *why = path + ": cannot open for writing";
    return nullptr;
  }
  std::unique_ptr<Writer> w(new Writer(path, std::move(out)));
  std::error_code ec;
  w->good_size_ = append ? std::filesystem::file_size(path, ec) : 0;
  if (ec) w->good_size_ = 0;
  return w;
}

std::unique_ptr<Writer> Writer::createAtomic(const std::string& path, std::string* why) {
  if (!checkReplaceable(path, why)) return nullptr;
  std::ofstream out(partialName(path), std::ios::trunc);
  if (!out.good()) {
    if (why) *why = path + ": cannot open for writing";
    return nullptr;
  }
  std::unique_ptr<Writer> w(new Writer(path, std::move(out)));
  w->atomic_ = true;
  return w;
}

Writer::~Writer() {
  if (atomic_ && !committed_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(partialName(path_), ec);
  }
}

bool Writer::commit(std::string* why) {
  if (!atomic_) return flush(why);
  if (failed_) {
    if (why) *why = path_ + ": write failed (disk full or file-size limit?)";
    return false;
  }
  out_.close();
  if (out_.fail()) {
    if (why) *why = path_ + ": write failed (disk full or file-size limit?)";
    return false;
  }
  std::error_code ec;
  std::filesystem::rename(partialName(path_), path_, ec);
  if (ec) {
    if (why) *why = path_ + ": cannot rename " + partialName(path_) + ": " + ec.message();
    return false;
  }
  committed_ = true;
  return true;
}

void Writer::separator() {
  if (row_started_) out_ << ',';
  row_started_ = true;
}

Writer& Writer::field(const std::string& s) {
  separator();
  out_ << s;
  return *this;
}

Writer& Writer::field(double v) {
  separator();
  out_ << formatDouble(v);
  return *this;
}

Writer& Writer::field(int v) {
  separator();
  out_ << v;
  return *this;
}

Writer& Writer::field(std::int64_t v) {
  separator();
  out_ << v;
  return *this;
}

Writer& Writer::empty() {
  separator();
  return *this;
}

Writer& Writer::endRow() {
  out_ << '\n';
  row_started_ = false;
  return *this;
}

Writer& Writer::row(const std::vector<std::string>& fields) {
  for (const auto& f : fields) field(f);
  return endRow();
}

bool Writer::flush(std::string* why) {
  if (!failed_) out_.flush();
  if (failed_ || !out_.good()) {
    if (!failed_ && !atomic_) {
      // Cut the partly written row (or rows) off: the file stays valid to its last full row.
      out_.close();
      std::error_code ec;
      std::filesystem::resize_file(path_, good_size_, ec);
    }
    failed_ = true;
    if (why) *why = path_ + ": write failed (disk full or file-size limit?)";
    return false;
  }
  if (!atomic_) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path_, ec);
    if (!ec) good_size_ = size;
  }
  return true;
}

}  // namespace nbv::csv
