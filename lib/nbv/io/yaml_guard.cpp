#include "nbv/io/yaml_guard.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <utility>
#include <vector>

namespace nbv {
namespace {

constexpr int kMaxDepth = 32;
constexpr std::size_t kMaxScalar = 1024;  // below FileStorage's own string limit
constexpr std::size_t kMaxNodes = 1u << 20;

struct Node {
  enum Kind { Scalar, Seq, Map } kind = Scalar;
  std::string text;  // Scalar: the emitted form (already quoted or normalized)
  std::string tag;   // Map only: e.g. "!!opencv-matrix"
  std::vector<std::pair<std::string, std::unique_ptr<Node>>> map;
  std::vector<std::unique_ptr<Node>> seq;
  bool isSimpleSeq() const {
    if (kind != Seq) return false;
    for (const auto& n : seq)
      if (n->kind != Scalar) return false;
    return true;
  }
};

struct Line {
  int no = 0;  // 1-based line number in the file
  std::size_t indent = 0;
  std::string text;  // without the comment and trailing spaces; indentation kept
};

struct Error {
  int line;
  std::string what;
};

bool isKeyStart(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || c == '_';
}
bool isKeyChar(char c) {
  return isKeyStart(c) || (c >= '0' && c <= '9') || c == '-';
}
bool isDigit(char c) {
  return c >= '0' && c <= '9';
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && s[b] == ' ') ++b;
  while (e > b && s[e - 1] == ' ') --e;
  return s.substr(b, e - b);
}

// ^[+-]?[0-9]+$
bool isIntegerText(const std::string& s) {
  std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  if (i == s.size()) return false;
  for (; i < s.size(); ++i)
    if (!isDigit(s[i])) return false;
  return true;
}

// ^[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?$
bool isRealText(const std::string& s) {
  std::size_t i = (!s.empty() && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
  std::size_t digits = 0;
  while (i < s.size() && isDigit(s[i])) ++i, ++digits;
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && isDigit(s[i])) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < s.size() && isDigit(s[i])) ++i, ++exp_digits;
    if (exp_digits == 0) return false;
  }
  return i == s.size();
}

bool isPlainName(const std::string& s) {
  if (s.empty() || !isKeyStart(s[0])) return false;
  for (char c : s)
    if (!(isKeyChar(c) || c == '.' || c == '/')) return false;
  return true;
}

class Parser {
 public:
  explicit Parser(std::vector<Line> lines) : lines_(std::move(lines)) {}

  std::unique_ptr<Node> document() {
    if (lines_.empty()) throw Error{0, "empty YAML document"};
    auto root = node(0);
    if (p_ < lines_.size()) throw Error{lines_[p_].no, "unexpected indentation or content"};
    if (root->kind != Node::Map) throw Error{lines_[0].no, "the document must be a map of keys"};
    return root;
  }

 private:
  std::unique_ptr<Node> make(Node::Kind kind, int line, int depth) {
    if (++nodes_ > kMaxNodes) throw Error{line, "too many values"};
    if (depth > kMaxDepth) throw Error{line, "nested too deeply"};
    auto n = std::make_unique<Node>();
    n->kind = kind;
    return n;
  }

  std::string content(std::size_t li) const { return lines_[li].text.substr(lines_[li].indent); }

  static bool isItem(const std::string& c) { return c[0] == '-' && (c.size() == 1 || c[1] == ' '); }

  // "key:" or "key: ..." at the start of c; *key and *rest set when it is.
  static bool splitKey(const std::string& c, std::string* key, std::string* rest) {
    if (c.empty() || !isKeyStart(c[0])) return false;
    std::size_t i = 1;
    while (i < c.size() && isKeyChar(c[i])) ++i;
    if (i >= c.size() || c[i] != ':' || (i + 1 < c.size() && c[i + 1] != ' ')) return false;
    if (i > 64) return false;
    *key = c.substr(0, i);
    *rest = trim(c.substr(i + 1));
    return true;
  }

  // The block node starting at line p_ (its indentation is the node's).
  std::unique_ptr<Node> node(int depth) {
    const std::string c = content(p_);
    std::string key, rest;
    if (isItem(c)) return blockSeq(depth);
    if (splitKey(c, &key, &rest)) return blockMap(depth);
    throw Error{lines_[p_].no, "expected 'key: value' or '- item', got '" + c.substr(0, 40) + "'"};
  }

  std::unique_ptr<Node> blockMap(int depth) {
    const std::size_t indent = lines_[p_].indent;
    const int first_line = lines_[p_].no;
    auto m = make(Node::Map, lines_[p_].no, depth);
    std::set<std::string> keys;
    while (p_ < lines_.size() && lines_[p_].indent == indent) {
      const int no = lines_[p_].no;
      std::string key, rest;
      if (!splitKey(content(p_), &key, &rest))
        throw Error{no, "expected 'key: value', got '" + content(p_).substr(0, 40) + "'"};
      if (!keys.insert(key).second) throw Error{no, "key '" + key + "' appears twice"};
      m->map.emplace_back(key, value(rest, indent, true, depth + 1));
    }
    if (p_ < lines_.size() && lines_[p_].indent > indent)
      throw Error{lines_[p_].no, "unexpected indentation"};
    checkMatrix(*m, first_line);
    return m;
  }

  // A map FileStorage may read as a matrix (it has rows, cols, dt, data or sizes) must be a
  // consistent, modest one: FileStorage allocates rows x cols before it counts the data.
  static void checkMatrix(const Node& m, int no) {
    const Node* rows = nullptr;
    const Node* cols = nullptr;
    const Node* dt = nullptr;
    const Node* data = nullptr;
    for (const auto& [k, v] : m.map) {
      if (k == "sizes") throw Error{no, "n-dimensional matrices are not supported"};
      if (k == "rows") rows = v.get();
      if (k == "cols") cols = v.get();
      if (k == "dt") dt = v.get();
      if (k == "data") data = v.get();
    }
    if (!rows && !cols && !dt && !data) return;
    if (!rows || !cols || !dt || !data) throw Error{no, "a matrix needs rows, cols, dt and data"};
    auto dim = [&](const Node* n, const char* what) {
      int v = 0;
      std::int64_t big = 0;
      const std::string& t = n->text;
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), big);
      if (n->kind != Node::Scalar || ec != std::errc() || ptr != t.data() + t.size() || big < 0 ||
          big > 100000)
        throw Error{no, std::string("matrix ") + what + " must be an integer in 0..100000"};
      v = static_cast<int>(big);
      return v;
    };
    const std::int64_t r = dim(rows, "rows"), c = dim(cols, "cols");
    const std::string& d = dt->text;
    const bool dt_ok = dt->kind == Node::Scalar &&
                       ((d.size() == 1 && std::string("ucwsifd").find(d[0]) != std::string::npos) ||
                        (d.size() == 2 && d[0] >= '1' && d[0] <= '4' &&
                         std::string("ucwsifd").find(d[1]) != std::string::npos));
    if (!dt_ok) throw Error{no, "matrix dt must be one of u c w s i f d (with 1-4 channels)"};
    const std::int64_t channels = d.size() == 2 ? d[0] - '0' : 1;
    if (data->kind != Node::Seq || !data->isSimpleSeq())
      throw Error{no, "matrix data must be a list of numbers"};
    for (const auto& v : data->seq)
      if (v->text.empty() || !(isDigit(v->text[0]) || v->text[0] == '-'))
        throw Error{no, "matrix data must be a list of numbers"};
    if (static_cast<std::int64_t>(data->seq.size()) != r * c * channels)
      throw Error{no, "matrix data holds " + std::to_string(data->seq.size()) +
                          " values, rows x cols x channels is " + std::to_string(r * c * channels)};
  }

  std::unique_ptr<Node> blockSeq(int depth) {
    const std::size_t indent = lines_[p_].indent;
    auto s = make(Node::Seq, lines_[p_].no, depth);
    while (p_ < lines_.size() && lines_[p_].indent == indent && isItem(content(p_))) {
      Line& l = lines_[p_];
      // "- rest": the rest becomes a line of its own, indented where it starts.
      std::size_t at = indent + 1;
      while (at < l.text.size() && l.text[at] == ' ') ++at;
      if (at >= l.text.size()) {
        s->seq.push_back(value("", indent, false, depth + 1));
        continue;
      }
      std::string key, rest;
      const std::string item = l.text.substr(at);
      if (isItem(item) || splitKey(item, &key, &rest)) {
        l.text.replace(indent, 1, " ");
        l.indent = at;
        s->seq.push_back(node(depth + 1));
      } else {
        s->seq.push_back(value(item, indent, false, depth + 1));
      }
    }
    if (p_ < lines_.size() && lines_[p_].indent > indent)
      throw Error{lines_[p_].no, "unexpected indentation"};
    return s;
  }

  // The value after "key:" or "- " on line p_ (rest of that line: `rest`); consumes its lines.
  std::unique_ptr<Node> value(std::string rest, std::size_t parent_indent, bool in_map, int depth) {
    const int no = lines_[p_].no;
    std::string tag;
    if (!rest.empty() && rest[0] == '!') {
      const std::size_t sp = rest.find(' ');
      tag = rest.substr(0, sp);
      rest = sp == std::string::npos ? "" : trim(rest.substr(sp));
      if (tag != "!!opencv-matrix")
        throw Error{no, "unsupported YAML tag '" + tag.substr(0, 40) + "'"};
    }
    if (rest.empty()) {
      ++p_;
      const bool nested = p_ < lines_.size() &&
                          (lines_[p_].indent > parent_indent ||
                           (in_map && lines_[p_].indent == parent_indent && isItem(content(p_))));
      if (!nested) throw Error{no, "missing value"};
      auto n = node(depth);
      if (!tag.empty() && n->kind != Node::Map)
        throw Error{no, "tag " + tag + " must be followed by a map"};
      n->tag = tag;
      return n;
    }
    if (rest[0] == '[' || rest[0] == '{') {
      // Gather the flow collection, which may span lines, until its brackets balance.
      // The bracket count carries over from line to line (each line is scanned once).
      std::string text = rest;
      Balance balance;
      balance.scan(text, no);
      while (!balance.closed()) {
        ++p_;
        if (p_ >= lines_.size()) throw Error{no, "unterminated '" + rest.substr(0, 1) + "'"};
        const std::string more = " " + trim(lines_[p_].text);
        balance.scan(more, lines_[p_].no);
        text += more;
      }
      ++p_;
      std::size_t pos = 0;
      auto n = flow(text, &pos, no, depth);
      skipSpaces(text, &pos);
      if (pos != text.size()) throw Error{no, "unexpected text after the closing bracket"};
      if (!tag.empty() && n->kind != Node::Map)
        throw Error{no, "tag " + tag + " must be followed by a map"};
      n->tag = tag;
      return n;
    }
    if (!tag.empty()) throw Error{no, "tag " + tag + " must be followed by a map"};
    ++p_;
    std::size_t pos = 0;
    if (rest[0] == '"' || rest[0] == '\'') {
      auto n = quoted(rest, &pos, no, depth);
      skipSpaces(rest, &pos);
      if (pos != rest.size()) throw Error{no, "unexpected text after the quoted string"};
      return n;
    }
    return plain(rest, no, depth);
  }

  // Open [ and { (outside quotes) of the text scanned so far.
  struct Balance {
    int open = 0;
    char quote = 0;
    void scan(const std::string& text, int no) {
      for (char c : text) {
        if (quote) {
          if (c == quote) quote = 0;
        } else if (c == '"' || c == '\'') {
          quote = c;
        } else if (c == '[' || c == '{') {
          ++open;
        } else if (c == ']' || c == '}') {
          if (--open < 0) throw Error{no, "unbalanced brackets"};
        }
      }
    }
    bool closed() const { return open == 0 && !quote; }
  };

  static void skipSpaces(const std::string& s, std::size_t* pos) {
    while (*pos < s.size() && s[*pos] == ' ') ++*pos;
  }

  std::unique_ptr<Node> flow(const std::string& s, std::size_t* pos, int no, int depth) {
    skipSpaces(s, pos);
    if (*pos >= s.size()) throw Error{no, "missing value"};
    const char c = s[*pos];
    if (c == '[' || c == '{') {
      const bool is_map = c == '{';
      const char close = is_map ? '}' : ']';
      auto n = make(is_map ? Node::Map : Node::Seq, no, depth);
      std::set<std::string> keys;
      ++*pos;
      skipSpaces(s, pos);
      if (*pos < s.size() && s[*pos] == close) {
        ++*pos;
        return n;
      }
      while (true) {
        skipSpaces(s, pos);
        if (is_map) {
          std::size_t k = *pos;
          if (k >= s.size() || !isKeyStart(s[k])) throw Error{no, "expected a key in '{ }'"};
          while (k < s.size() && isKeyChar(s[k])) ++k;
          if (k >= s.size() || s[k] != ':' || k - *pos > 64)
            throw Error{no, "expected 'key: value' in '{ }'"};
          std::string key = s.substr(*pos, k - *pos);
          if (!keys.insert(key).second) throw Error{no, "key '" + key + "' appears twice"};
          *pos = k + 1;
          n->map.emplace_back(key, flowValue(s, pos, no, depth + 1));
        } else {
          n->seq.push_back(flowValue(s, pos, no, depth + 1));
        }
        skipSpaces(s, pos);
        if (*pos >= s.size()) throw Error{no, std::string("missing '") + close + "'"};
        if (s[*pos] == close) {
          ++*pos;
          if (is_map) checkMatrix(*n, no);
          return n;
        }
        if (s[*pos] != ',') throw Error{no, std::string("expected ',' or '") + close + "'"};
        ++*pos;
      }
    }
    throw Error{no, "expected '[' or '{'"};
  }

  std::unique_ptr<Node> flowValue(const std::string& s, std::size_t* pos, int no, int depth) {
    skipSpaces(s, pos);
    if (*pos >= s.size()) throw Error{no, "missing value"};
    const char c = s[*pos];
    if (c == '[' || c == '{') return flow(s, pos, no, depth);
    if (c == '"' || c == '\'') return quoted(s, pos, no, depth);
    if (c == '!') throw Error{no, "tags inside '[ ]' or '{ }' are not supported"};
    const std::size_t b = *pos;
    while (*pos < s.size() && s[*pos] != ',' && s[*pos] != ']' && s[*pos] != '}') ++*pos;
    return plain(trim(s.substr(b, *pos - b)), no, depth);
  }

  std::unique_ptr<Node> quoted(const std::string& s, std::size_t* pos, int no, int depth) {
    const char q = s[*pos];
    std::string out;
    std::size_t i = *pos + 1;
    while (true) {
      if (i >= s.size()) throw Error{no, "unterminated quoted string"};
      if (s[i] == q) {
        if (q == '\'' && i + 1 < s.size() && s[i + 1] == '\'') {
          out += '\'';
          i += 2;
          continue;
        }
        break;
      }
      if (s[i] == '\\') throw Error{no, "escape sequences in quoted strings are not supported"};
      if (s[i] == '"') throw Error{no, "a '\"' inside a quoted string is not supported"};
      out += s[i++];
    }
    *pos = i + 1;
    if (out.size() > kMaxScalar) throw Error{no, "string longer than 1024 characters"};
    auto n = make(Node::Scalar, no, depth);
    n->text = "\"" + out + "\"";
    return n;
  }

  std::unique_ptr<Node> plain(const std::string& t, int no, int depth) {
    if (t.empty()) throw Error{no, "missing value"};
    if (t.size() > kMaxScalar) throw Error{no, "value longer than 1024 characters"};
    const std::string shown = "'" + t.substr(0, 40) + "'";
    if (std::string("&*!|>%@`-?:,[]{}#").find(t[0]) != std::string::npos && !isRealText(t))
      throw Error{no, "unsupported YAML value " + shown};
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] == '"' || t[i] == '\\') throw Error{no, "unsupported character in " + shown};
      if (t[i] == ':' && (i + 1 == t.size() || t[i + 1] == ' '))
        throw Error{no, "a map cannot start inside a value: " + shown};
    }
    auto n = make(Node::Scalar, no, depth);
    if (isIntegerText(t)) {
      std::size_t b = (t[0] == '+' || t[0] == '-') ? 1 : 0;
      const bool neg = t[0] == '-';
      while (b + 1 < t.size() && t[b] == '0') ++b;  // leading zeros would read as octal
      const std::string digits = t.substr(b);
      std::int64_t v = 0;
      const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
      const bool fits = ec == std::errc() && ptr == digits.data() + digits.size() &&
                        v <= static_cast<std::int64_t>(std::numeric_limits<int>::max());
      n->text = (neg && digits != "0" ? "-" : "") + digits + (fits ? "" : ".");
    } else if (isRealText(t)) {
      const std::size_t b = t[0] == '+' ? 1 : 0;
      double v = 0.0;
      const auto [ptr, ec] = std::from_chars(t.data() + b, t.data() + t.size(), v);
      if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v))
        throw Error{no, "number " + shown + " is out of the range of a double"};
      char buf[64];
      const auto res = std::to_chars(buf, buf + sizeof buf, v);
      std::string out(buf, res.ptr);
      if (out.find_first_of(".e") == std::string::npos) out += ".";
      n->text = out;
    } else if (isPlainName(t)) {
      n->text = t;
    } else {
      n->text = "\"" + t + "\"";
    }
    return n;
  }

  std::vector<Line> lines_;
  std::size_t p_ = 0;
  std::size_t nodes_ = 0;
};

// Canonical block YAML as FileStorage writes it (3-space indentation, flow lists of scalars
// wrapped every 8 values).
void emitFlowSeq(const Node& n, std::size_t indent, std::string* out) {
  if (n.seq.empty()) {
    *out += "[]";
    return;
  }
  *out += "[ ";
  for (std::size_t i = 0; i < n.seq.size(); ++i) {
    if (i > 0) {
      *out += ",";
      *out += (i % 8 == 0) ? "\n" + std::string(indent + 3, ' ') : " ";
    }
    *out += n.seq[i]->text;
  }
  *out += " ]";
}

void emitBlock(const Node& n, std::size_t indent, std::string* out);

// The part after "key:" or "-".
void emitValue(const Node& n, std::size_t indent, std::string* out) {
  if (n.kind == Node::Scalar) {
    *out += " " + n.text + "\n";
  } else if (n.kind == Node::Seq && n.isSimpleSeq()) {
    *out += " ";
    emitFlowSeq(n, indent, out);
    *out += "\n";
  } else if ((n.kind == Node::Map && n.map.empty()) || (n.kind == Node::Seq && n.seq.empty())) {
    *out += n.kind == Node::Map ? " {}\n" : " []\n";
  } else {
    if (!n.tag.empty()) *out += " " + n.tag;
    *out += "\n";
    emitBlock(n, indent + 3, out);
  }
}

void emitBlock(const Node& n, std::size_t indent, std::string* out) {
  const std::string pad(indent, ' ');
  if (n.kind == Node::Map) {
    for (const auto& [k, v] : n.map) {
      *out += pad + k + ":";
      emitValue(*v, indent, out);
    }
  } else {
    for (const auto& v : n.seq) {
      *out += pad + "-";
      emitValue(*v, indent, out);
    }
  }
}

// Removes a comment ('#' at the start or after a space, outside quotes) and trailing blanks;
// false (and *bad) on a control character.
bool stripComment(std::string* raw, std::string* bad) {
  std::string& s = *raw;
  char quote = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 && c != '\t') {
      *bad = "control character in the file (not a text file?)";
      return false;
    }
    if (quote) {
      if (s[i] == quote) quote = 0;
    } else if ((s[i] == '"' || s[i] == '\'') &&
               (i == 0 || std::string(" [{,:").find(s[i - 1]) != std::string::npos)) {
      quote = s[i];
    } else if (s[i] == '#' && (i == 0 || s[i - 1] == ' ' || s[i - 1] == '\t')) {
      s.resize(i);
      break;
    }
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.pop_back();
  return true;
}

// Where the reader is in the file's one document.
struct DocumentState {
  bool in_doc = false, header_seen = false, ended = false;
};

// A %YAML directive, '---' or '...' line (non-empty, comment stripped): true when `raw` is one
// (consumed, *doc updated), with *bad set when it is out of place. `content` says whether a
// content line came before.
bool documentMarker(const std::string& raw, bool content, DocumentState* doc, std::string* bad) {
  if (raw[0] == '%') {
    if (doc->in_doc || doc->header_seen || raw.compare(0, 5, "%YAML") != 0)
      *bad = "unexpected YAML directive '" + raw.substr(0, 20) + "'";
    doc->header_seen = true;
    return true;
  }
  if (raw.compare(0, 3, "---") == 0 && (raw.size() == 3 || raw[3] == ' ')) {
    if (doc->in_doc || content)
      *bad = "a second YAML document ('---'); nbv reads files with one document";
    else if (trim(raw.substr(3)).size() > 0)
      *bad = "content on the '---' line";
    doc->in_doc = true;
    return true;
  }
  if (raw == "...") {
    doc->ended = true;
    return true;
  }
  return false;
}

std::vector<Line> splitLines(const std::string& text, std::string* why_text, int* why_line) {
  std::vector<Line> lines;
  std::size_t b = 0;
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) b = 3;  // UTF-8 byte-order mark
  int no = 0;
  DocumentState doc;
  std::string bad;
  auto fail = [&](const std::string& what) {
    *why_line = no;
    *why_text = what;
    return std::vector<Line>{};
  };
  while (b <= text.size()) {
    std::size_t e = text.find('\n', b);
    if (e == std::string::npos) e = text.size();
    std::string raw = text.substr(b, e - b);
    b = e + 1;
    ++no;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    if (!stripComment(&raw, &bad)) return fail(bad);
    if (raw.empty()) continue;
    if (doc.ended) return fail("content after the end of the YAML document ('...')");
    if (documentMarker(raw, !lines.empty(), &doc, &bad)) {
      if (!bad.empty()) return fail(bad);
      continue;
    }
    Line l;
    l.no = no;
    while (l.indent < raw.size() && raw[l.indent] == ' ') ++l.indent;
    if (raw[l.indent] == '\t') return fail("tab in the indentation (YAML indents with spaces)");
    for (char& c : raw)
      if (c == '\t') c = ' ';
    l.text = raw;
    lines.push_back(std::move(l));
  }
  return lines;
}

}  // namespace

bool canonicalYaml(const std::string& text, const std::string& name, std::string* canonical,
                   std::string* why) {
  auto fail = [&](int line, const std::string& what) {
    if (why) *why = name + (line > 0 ? ":" + std::to_string(line) : "") + ": " + what;
    return false;
  };
  if (text.size() > kMaxYamlBytes)
    return fail(0, "larger than " + std::to_string(kMaxYamlBytes >> 20) + " MiB, not an nbv file");
  if (text.find('\0') != std::string::npos) return fail(0, "binary file, not YAML");
  std::string bad;
  int bad_line = 0;
  std::vector<Line> lines = splitLines(text, &bad, &bad_line);
  if (!bad.empty()) return fail(bad_line, bad);
  try {
    Parser parser(std::move(lines));
    const auto root = parser.document();
    std::string out = "%YAML:1.0\n---\n";
    emitBlock(*root, 0, &out);
    *canonical = std::move(out);
    return true;
  } catch (const Error& e) {
    return fail(e.line, e.what);
  }
}

bool openYamlFile(const std::string& path, cv::FileStorage* fs, std::string* why) {
  auto fail = [&](const std::string& what) {
    if (why) *why = path + ": " + what;
    return false;
  };
  std::ifstream in(path, std::ios::binary);
  if (!in.good()) return fail("cannot open");
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMaxYamlBytes)
      return fail("larger than " + std::to_string(kMaxYamlBytes >> 20) + " MiB, not an nbv file");
  }
  if (in.bad()) return fail("read error (a folder?)");
  std::string canonical;
  if (!canonicalYaml(text, path, &canonical, why)) return false;
  try {
    if (!fs->open(canonical,
                  cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML))
      return fail("not a readable OpenCV YAML file");
  } catch (const cv::Exception& e) {
    return fail(std::string("corrupt YAML: ") + e.what());
  } catch (const std::exception& e) {
    return fail(std::string("corrupt YAML: ") + e.what());
  }
  return true;
}

bool toIntChecked(double v, int lo, int hi, int* out) {
  if (!(v >= lo && v <= hi) || v != std::floor(v)) return false;
  *out = static_cast<int>(v);
  return true;
}

}  // namespace nbv
