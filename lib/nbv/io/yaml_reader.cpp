#include "nbv/io/yaml_reader.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace nbv {
namespace {

struct Error {
  int line;  // 1-based; 0: no line
  std::string what;
};

int lineOf(const YAML::Mark& m) {
  return m.is_null() ? 0 : m.line + 1;
}

// The limits, on yaml-cpp's events: one pass over the file before a tree is built, so neither an
// alias bomb, nor a cycle of aliases, nor deep nesting reaches yaml-cpp's node builder or a walk
// of its tree.
class Limits : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override {
    if (++documents_ > 1)
      throw Error{lineOf(mark),
                  "a second YAML document ('---'); nbv reads files with one document"};
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    value(mark, Kind::Null, "");
    anchored(anchor, 1);
  }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t anchor) override {
    for (const Open& o : open_)
      if (o.anchor == anchor) throw Error{lineOf(mark), "an alias to the node that holds it"};
    const auto it = sizes_.find(anchor);
    value(mark, Kind::Alias, "", it == sizes_.end() ? 1 : it->second);
  }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                const std::string& text) override {
    if (text.size() > kMaxYamlScalar)
      throw Error{lineOf(mark),
                  "value longer than " + std::to_string(kMaxYamlScalar) + " characters"};
    value(mark, Kind::Scalar, text);
    anchored(anchor, 1);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                       YAML::EmitterStyle::value) override {
    start(mark, false, anchor);
  }
  void OnSequenceEnd() override { end(); }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t anchor,
                  YAML::EmitterStyle::value) override {
    start(mark, true, anchor);
  }
  void OnMapEnd() override { end(); }

 private:
  enum class Kind { Scalar, Null, Alias, Collection };
  struct Open {
    bool is_map = false;
    YAML::anchor_t anchor = YAML::NullAnchor;
    std::size_t values_before = 0;
    bool want_key = true;
    std::set<std::string> keys;
  };

  // A value (`count` values when it is an alias) in the innermost open collection.
  void value(const YAML::Mark& mark, Kind kind, const std::string& text, std::size_t count = 1) {
    values_ += count;
    if (values_ > kMaxYamlValues)
      throw Error{lineOf(mark), "more than " + std::to_string(kMaxYamlValues) +
                                    " values (aliases counted as what they stand for)"};
    if (open_.empty() || !open_.back().is_map) return;
    Open& m = open_.back();
    m.want_key = !m.want_key;
    if (m.want_key) return;  // that was the key's value
    if (kind == Kind::Null) throw Error{lineOf(mark), "expected 'key: value', got an empty key"};
    if (kind != Kind::Scalar) throw Error{lineOf(mark), "a key must be a name, not a list or map"};
    if (text.empty()) throw Error{lineOf(mark), "expected 'key: value', got an empty key"};
    if (!m.keys.insert(text).second)
      throw Error{lineOf(mark), "key '" + text.substr(0, 64) + "' appears twice"};
  }
  void start(const YAML::Mark& mark, bool is_map, YAML::anchor_t anchor) {
    value(mark, Kind::Collection, "");
    if (static_cast<int>(open_.size()) >= kMaxYamlDepth)
      throw Error{lineOf(mark),
                  "nested too deeply (more than " + std::to_string(kMaxYamlDepth) + " levels)"};
    Open o;
    o.is_map = is_map;
    o.anchor = anchor;
    o.values_before = values_;
    open_.push_back(std::move(o));
  }
  void end() {
    const Open o = std::move(open_.back());
    open_.pop_back();
    anchored(o.anchor, values_ - o.values_before + 1);
  }
  void anchored(YAML::anchor_t anchor, std::size_t size) {
    if (anchor != YAML::NullAnchor) sizes_[anchor] = size;
  }

  int documents_ = 0;
  std::size_t values_ = 0;
  std::vector<Open> open_;
  std::map<YAML::anchor_t, std::size_t> sizes_;
};

// dt of OpenCV's matrices: a type letter, optionally after a channel count 1..4.
bool matrixType(const std::string& dt, int* depth, int* channels) {
  static const std::string kLetters = "ucwsifd";
  static const int kDepths[] = {CV_8U, CV_8S, CV_16U, CV_16S, CV_32S, CV_32F, CV_64F};
  std::size_t at = 0;
  *channels = 1;
  if (dt.size() == 2 && dt[0] >= '1' && dt[0] <= '4') {
    *channels = dt[0] - '0';
    at = 1;
  }
  if (dt.size() != at + 1) return false;
  const std::size_t k = kLetters.find(dt[at]);
  if (k == std::string::npos) return false;
  *depth = kDepths[k];
  return true;
}

bool isMatrixMap(const YAML::Node& n) {
  return n.IsDefined() && n.IsMap() &&
         (n.Tag() == "tag:yaml.org,2002:opencv-matrix" ||
          (yamlHas(n, "rows") && yamlHas(n, "cols") && yamlHas(n, "data")));
}

// A matrix map must be a consistent, modest one: its reader allocates rows x cols.
void checkMatrix(const YAML::Node& m) {
  // The line of its first key: the map's own mark is its tag's, on the parent's line.
  const int no = lineOf(m.size() > 0 ? m.begin()->first.Mark() : m.Mark());
  if (yamlHas(m, "sizes")) throw Error{no, "n-dimensional matrices are not supported"};
  const bool tagged = m.Tag() == "tag:yaml.org,2002:opencv-matrix";
  if (!yamlHas(m, "rows") || !yamlHas(m, "cols") || !yamlHas(m, "data") ||
      (tagged && !yamlHas(m, "dt")))
    throw Error{no, tagged ? "a matrix needs rows, cols, dt and data"
                           : "a matrix needs rows, cols and data"};
  auto dim = [&](const char* what) {
    double v = 0;
    int out = 0;
    if (!yamlNumber(m[what], &v) || !toIntChecked(v, 0, 100000, &out))
      throw Error{no, std::string("matrix ") + what + " must be an integer in 0..100000"};
    return static_cast<long long>(out);
  };
  const long long r = dim("rows"), c = dim("cols");
  int depth = CV_64F, channels = 1;
  std::string dt = "d";
  if (yamlHas(m, "dt") && (!yamlText(m["dt"], &dt) || !matrixType(dt, &depth, &channels)))
    throw Error{no, "matrix dt must be one of u c w s i f d (with 1-4 channels)"};
  const YAML::Node data = m["data"];
  double v = 0;
  if (!data.IsSequence()) throw Error{no, "matrix data must be a list of numbers"};
  for (const YAML::Node& x : data)
    if (!yamlNumber(x, &v)) throw Error{no, "matrix data must be a list of numbers"};
  if (static_cast<long long>(data.size()) != r * c * channels)
    throw Error{no, "matrix data holds " + std::to_string(data.size()) +
                        " values, rows x cols x channels is " + std::to_string(r * c * channels)};
}

// The checks of the tree (its depth and size are bounded by the limits of the event pass).
void checkTree(const YAML::Node& n) {
  if (isMatrixMap(n)) checkMatrix(n);
  if (n.IsMap())
    for (const auto& kv : n) checkTree(kv.second);
  else if (n.IsSequence())
    for (const YAML::Node& item : n) checkTree(item);
}

bool isKeyChar(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

}  // namespace

// One pass over the text, outside quotes and comments, with the open brackets of flow
// collections (which may span lines) on a stack. A space goes after the ':' that ends a key
// (a ':' right after a key character) when a value follows it directly:
//   "key:[" and "key:{" anywhere;
//   in "{ }", the first ':' of an entry (after '{' or ','), as in "{ id:0, x:1.5 }", which
//   FileStorage writes;
//   outside "[ ]" and "{ }", the first ':' of a line whose indentation (and "- ") is followed by
//   a key, as in "Viewer.PointSize:2" (ORB-SLAM2's settings).
std::string normalizeOpenCvYaml(std::string text) {
  const std::size_t bom = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // UTF-8 BOM
  if (text.compare(bom, 6, "%YAML:") == 0)
    text.erase(bom, std::min(text.find('\n', bom), text.size()) - bom);
  std::string out;
  out.reserve(text.size() + text.size() / 16);
  std::string open;                           // the open '[' and '{'
  bool entry_key = false;                     // in '{ }', before the first ':' of an entry
  enum { Indent, Key, Other } line = Indent;  // where in a line outside '[ ]' and '{ }'
  char quote = 0;
  bool comment = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const char prev = i > 0 ? text[i - 1] : '\n';
    const char next = i + 1 < text.size() ? text[i + 1] : '\n';
    out += c;
    if (c == '\n') {
      comment = false;
      line = Indent;
      continue;
    }
    if (comment) continue;
    if (quote) {
      if (c == quote) quote = 0;
      continue;
    }
    const bool block_key = open.empty() && line == Key;
    if (line == Indent && !(c == ' ' || (c == '-' && next == ' ')))
      line = isKeyChar(c) && c != '-' && c != '.' ? Key : Other;
    else if (line == Key && !isKeyChar(c))
      line = Other;
    if ((c == '"' || c == '\'') && std::string(" \t\n[{,:").find(prev) != std::string::npos) {
      quote = c;
    } else if (c == '#' && (prev == ' ' || prev == '\t' || prev == '\n')) {
      comment = true;
    } else if (c == '[' || c == '{') {
      open += c;
      entry_key = c == '{';
    } else if (c == ']' || c == '}') {
      if (!open.empty()) open.pop_back();
      entry_key = false;
    } else if (c == ',') {
      entry_key = !open.empty() && open.back() == '{';
    } else if (c == ':' && isKeyChar(prev)) {
      const bool value_follows = std::string(" \t\n\r,]}").find(next) == std::string::npos;
      if (next == '[' || next == '{' || ((entry_key || block_key) && value_follows)) out += ' ';
      entry_key = false;
    }
  }
  return out;
}

std::optional<YamlFile> parseYaml(const std::string& text, const std::string& name,
                                  std::string* why, const std::string& kind) {
  auto fail = [&](int line, const std::string& what) -> std::optional<YamlFile> {
    if (why) *why = name + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what;
    return std::nullopt;
  };
  if (text.size() > kMaxYamlBytes)
    return fail(0, "too large for a " + kind + " (larger than " +
                       std::to_string(kMaxYamlBytes >> 20) + " MiB)");
  if (text.find('\0') != std::string::npos) return fail(0, "binary file, not YAML");
  const std::string normal = normalizeOpenCvYaml(text);
  try {
    std::istringstream in(normal);
    YAML::Parser parser(in);
    Limits limits;
    if (!parser.HandleNextDocument(limits)) return fail(0, "empty YAML file");
    while (parser.HandleNextDocument(limits)) {
    }
    YamlFile out{name, YAML::Load(normal)};
    if (!out.root.IsMap())
      return fail(lineOf(out.root.Mark()), "not a YAML map (the document must be a map of keys)");
    checkTree(out.root);
    return out;
  } catch (const Error& e) {
    return fail(e.line, e.what);
  } catch (const YAML::Exception& e) {
    const std::string at = e.mark.is_null()
                               ? ""
                               : "line " + std::to_string(e.mark.line + 1) + ", column " +
                                     std::to_string(e.mark.column + 1) + ": ";
    return fail(0, "corrupt YAML: " + at + e.msg);
  } catch (const std::exception& e) {
    return fail(0, std::string("corrupt YAML: ") + e.what());
  }
}

std::optional<std::string> readBoundedText(const std::string& path, std::size_t max_bytes,
                                           const std::string& kind, std::string* why) {
  auto fail = [&](const std::string& what) -> std::optional<std::string> {
    if (why) *why = path + ": " + what;
    return std::nullopt;
  };
  std::ifstream in(path, std::ios::binary);
  if (!in.good()) return fail("cannot open");
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes)
      return fail("too large for a " + kind + " (larger than " + std::to_string(max_bytes >> 20) +
                  " MiB)");
  }
  if (in.bad()) return fail("read error (a folder?)");
  return text;
}

std::optional<YamlFile> readYamlFile(const std::string& path, std::string* why,
                                     const std::string& kind) {
  const auto text = readBoundedText(path, kMaxYamlBytes, kind, why);
  if (!text) return std::nullopt;
  return parseYaml(*text, path, why, kind);
}

YAML::Node yamlChild(const YAML::Node& map, const std::string& key) {
  if (!map.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  const YAML::Node child = map[key];
  return child ? child : YAML::Node(YAML::NodeType::Undefined);
}

bool yamlHas(const YAML::Node& map, const std::string& key) {
  const YAML::Node n = yamlChild(map, key);
  return n.IsDefined() && !n.IsNull();
}

bool yamlNumber(const YAML::Node& node, double* out) {
  if (!node.IsDefined() || !node.IsScalar() || node.Tag() == "!") return false;
  return YAML::convert<double>::decode(node, *out);
}

bool yamlText(const YAML::Node& node, std::string* out) {
  if (!node.IsDefined() || !node.IsScalar()) return false;
  *out = node.Scalar();
  return true;
}

bool yamlIsString(const YAML::Node& node) {
  double v = 0;
  return node.IsDefined() && node.IsScalar() && (node.Tag() == "!" || !yamlNumber(node, &v));
}

bool yamlMatrix(const YAML::Node& node, cv::Mat* out) {
  if (!isMatrixMap(node)) return false;
  try {
    checkMatrix(node);
  } catch (const Error&) {
    return false;
  }
  int depth = CV_64F, channels = 1;
  std::string dt;
  if (yamlText(yamlChild(node, "dt"), &dt)) matrixType(dt, &depth, &channels);
  double rows = 0;
  yamlNumber(node["rows"], &rows);
  std::vector<double> v;
  for (const YAML::Node& x : node["data"]) {
    double d = 0;
    yamlNumber(x, &d);
    v.push_back(d);
  }
  if (v.empty()) {
    *out = cv::Mat();
    return true;
  }
  cv::Mat m = cv::Mat(v, true).reshape(channels, static_cast<int>(rows));
  m.convertTo(*out, depth);
  return true;
}

bool toIntChecked(double v, int lo, int hi, int* out) {
  if (!(v >= lo && v <= hi) || v != std::floor(v)) return false;
  *out = static_cast<int>(v);
  return true;
}

}  // namespace nbv
