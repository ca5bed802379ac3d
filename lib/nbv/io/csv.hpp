// Tiny CSV helpers shared by the sequence, pose, target and observation files: a line reader that
// knows its file and line number, strict number parsing whose errors name file:line and column,
// and a writer that prints doubles so that they read back bit for bit.
//
// Dialect: fields separated by ',', no quoting (no file of nbv needs it), surrounding
// spaces and a trailing '\r' (files written on Windows) ignored, blank lines skipped.
#pragma once

#include <cstdint>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace nbv::csv {

/// Splits one line at ',' and trims spaces and tabs around each field. "" gives one empty field;
/// "a,,b" gives {"a", "", "b"}.
std::vector<std::string> splitRow(const std::string& line);

/// Where a value came from, for error messages: "file:line: column 3 ('x')".
struct Location {
  std::string file;
  int line = 0;
  int column = 0;    ///< 1-based
  std::string name;  ///< column name from the header, may be empty
  std::string str() const;
};

/// Strict parsing of a finite double: the whole field must be a number ("1", "-2.5e-3").
/// Rejects "", "abc", "1x", "nan", "inf": returns false and *why = "<location>: '<text>' is not a
/// finite number" (or "empty value").
bool parseDouble(const std::string& text, const Location& where, double* out, std::string* why);

/// parseDouble, then a range check: a value outside [lo, hi] is refused with
/// *why = "<location>: <value> <unit> is outside the range [lo, hi] <unit>".
bool parseDoubleIn(const std::string& text, const Location& where, double lo, double hi,
                   const std::string& unit, double* out, std::string* why);

/// Strict parsing of an integer (optional sign, digits only) that fits in int64.
bool parseInt64(const std::string& text, const Location& where, std::int64_t* out,
                std::string* why);

/// As parseInt64, additionally within the range of int.
bool parseInt(const std::string& text, const Location& where, int* out, std::string* why);

/// Shortest decimal text that parses back to exactly the same double (std::to_chars), so a file
/// written and read again round-trips bit for bit. Non-finite values print as "nan"/"inf" (which
/// parseDouble rejects on purpose: they are never valid data).
std::string formatDouble(double v);

/// A row read from a file: its 1-based line number and its fields.
struct Row {
  int line = 0;
  std::vector<std::string> fields;
};

/// Reads a CSV file line by line (streaming: one line in memory). Blank lines are skipped.
class Reader {
 public:
  /// nullptr (and *why = "<path>: cannot open") when the file cannot be read.
  static std::unique_ptr<Reader> open(const std::string& path, std::string* why);

  /// Next non-blank row; false at the end of the file. A UTF-8 byte-order mark before the first
  /// line is ignored. A last line without its line end (a file cut short by a killed writer) is
  /// not returned: it is dropped and reported by truncation().
  bool next(Row* row);
  /// After next() returned false: "<file>:<line>: last row has no line end (file cut short?);
  /// dropped", or "" when the file ended cleanly.
  const std::string& truncation() const { return truncation_; }

  const std::string& path() const { return path_; }
  /// Location of field `column` (0-based index) of `row`, named after `header` when given.
  Location at(const Row& row, std::size_t column,
              const std::vector<std::string>* header = nullptr) const;

 private:
  Reader(std::string path, std::ifstream in) : path_(std::move(path)), in_(std::move(in)) {}
  std::string path_;
  std::ifstream in_;
  int line_ = 0;
  std::string truncation_;
};

/// Writes CSV rows; doubles through formatDouble. The caller flushes when a unit of data (a frame)
/// is complete, so that a killed run leaves whole rows behind.
class Writer {
 public:
  /// A log written row by row under its final name. nullptr (and *why = "<path>: cannot open
  /// for writing") on failure. append = false truncates the file. When a flush fails (full
  /// disk, file-size limit) the file is cut back to what the last successful flush wrote, so it
  /// stays valid to its last full row.
  static std::unique_ptr<Writer> create(const std::string& path, bool append, std::string* why);
  /// A table written whole: rows go to partialName(path) and commit() renames it to `path`; a
  /// writer destroyed without a successful commit() removes the temporary.
  static std::unique_ptr<Writer> createAtomic(const std::string& path, std::string* why);
  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  Writer& field(const std::string& s);
  Writer& field(double v);
  Writer& field(int v);
  Writer& field(std::int64_t v);
  Writer& empty();  ///< an empty field (unknown value)
  /// Ends the row. Each row of a file must have the same number of fields (not enforced).
  Writer& endRow();
  /// Writes a whole header or text row.
  Writer& row(const std::vector<std::string>& fields);
  /// Flushes to the OS; false (with *why naming the file) if any write so far failed.
  bool flush(std::string* why);
  /// createAtomic only: flushes, closes and renames the temporary to the final name. False with
  /// *why naming the file when anything failed (the temporary is then removed).
  bool commit(std::string* why);

  const std::string& path() const { return path_; }

 private:
  Writer(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  void separator();
  std::string path_;
  std::ofstream out_;
  bool row_started_ = false;
  bool atomic_ = false, committed_ = false, failed_ = false;
  std::uintmax_t good_size_ = 0;  // bytes on disk after the last successful flush
};

}  // namespace nbv::csv
