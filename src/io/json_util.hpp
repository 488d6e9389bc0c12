// Internal JSON helpers shared by every reader of JSON files (calibration files,
// placement models). Not installed; only src/ includes it (nlohmann is private).
//
// One mechanism for all of them: parse_json_document() runs nlohmann's SAX
// parser over a byte-counting iterator and builds the document itself, so it
// knows the position of every '{', '[' and key. It rejects, with
// "source:line:column:", a syntax error, a key that occurs twice in one object
// and nesting deeper than kMaxJsonDepth (which bounds the memory and time of
// the parse and of everything that walks the document afterwards).
// JsonLocator then finds the position of a value by its path for the readers'
// own error messages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "imucal/result.hpp"
#include "io/file_util.hpp"

namespace imucal::detail {

/// The deepest nesting of arrays and objects a JSON file may have (the
/// calibration file needs 4 levels, the placement model 4).
inline constexpr int kMaxJsonDepth = 64;

/// "source:line:column: " of a byte offset into text.
inline std::string source_location(const std::string& source, std::string_view text,
                                   std::size_t offset) {
  const TextPosition p = position_of_offset(text, offset);
  return source + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) + ": ";
}

/// One step of a path into a JSON document: an object key or an array index.
struct JsonPathStep {
  std::string key;  ///< the key, when index < 0
  long index = -1;  ///< >= 0 for an array element
};

/// A path into a JSON document (`sensors.thigh_l.up[2]`).
using JsonPath = std::vector<JsonPathStep>;

/// The path `base` extended by the key `key`.
inline JsonPath json_path_key(JsonPath base, std::string key) {
  base.push_back({std::move(key), -1});
  return base;
}

/// The path `base` extended by the array index `i`.
inline JsonPath json_path_index(JsonPath base, std::size_t i) {
  base.push_back({std::string(), static_cast<long>(i)});
  return base;
}

/// `accelerometer.matrix[1][2]`; "" for the root.
inline std::string json_path_string(const JsonPath& path) {
  std::string s;
  for (const auto& st : path) {
    if (st.index >= 0) {
      s += "[" + std::to_string(st.index) + "]";
    } else {
      if (!s.empty()) s += '.';
      s += st.key;
    }
  }
  return s;
}

/// "syntax error while parsing value - ..." from "[json.exception.parse_error.101] parse
/// error at line 2, column 6: syntax error ...".
inline std::string strip_nlohmann_prefix(const std::string& what) {
  std::string s = what;
  if (!s.empty() && s.front() == '[') {
    const std::size_t close = s.find("] ");
    if (close != std::string::npos) s = s.substr(close + 2);
  }
  if (s.rfind("parse error", 0) == 0) {
    const std::size_t colon = s.find(": ");
    if (colon != std::string::npos) s = s.substr(colon + 2);
  }
  return s;
}

/// A pointer into the text that records, in a shared cursor, how far the
/// parser has read: nlohmann's input adapter advances its copy one byte at a
/// time, so `*cursor - begin` is the number of bytes consumed.
class CountingCharIterator {
 public:
  using iterator_category = std::forward_iterator_tag;  ///< iterator traits
  using value_type = char;                              ///< iterator traits
  using difference_type = std::ptrdiff_t;               ///< iterator traits
  using pointer = const char*;                          ///< iterator traits
  using reference = const char&;                        ///< iterator traits

  CountingCharIterator() = default;
  /// An iterator at p that records its progress in *cursor.
  CountingCharIterator(const char* p, const char** cursor) : p_(p), cursor_(cursor) {}
  /// The current byte.
  reference operator*() const { return *p_; }
  /// Advances and records the new position.
  CountingCharIterator& operator++() {
    ++p_;
    if (cursor_) *cursor_ = p_;
    return *this;
  }
  /// Advances and records the new position.
  CountingCharIterator operator++(int) {
    CountingCharIterator old = *this;
    ++*this;
    return old;
  }
  /// Same position.
  friend bool operator==(const CountingCharIterator& a, const CountingCharIterator& b) {
    return a.p_ == b.p_;
  }
  /// Different positions.
  friend bool operator!=(const CountingCharIterator& a, const CountingCharIterator& b) {
    return a.p_ != b.p_;
  }

 private:
  const char* p_ = nullptr;
  const char** cursor_ = nullptr;
};

/// True when an object type appends in O(1) (nlohmann::ordered_map, a vector
/// of members whose own insertion searches the whole object first).
template <typename Object, typename = void>
struct appends_members : std::false_type {};
/// (see above)
template <typename Object>
struct appends_members<
    Object, std::void_t<decltype(std::declval<Object&>().emplace_back(
                std::declval<std::string>(), std::declval<typename Object::mapped_type>()))>>
    : std::true_type {};

/// Names a duplicated key for the error message: gets the path of the object
/// and the key, returns e.g. "duplicate sensor name \"thigh_l\"".
using JsonDuplicateNamer = std::string (*)(const JsonPath& object_path, const std::string& key);

/// The SAX handler of parse_json_document(): builds the document (as
/// nlohmann's own DOM parser does) and stops at the first syntax error,
/// duplicate key or nesting deeper than the limit, recording where.
template <typename Json>
class JsonDocumentBuilder final : public nlohmann::json_sax<Json> {
 public:
  using number_integer_t = typename Json::number_integer_t;    ///< SAX types
  using number_unsigned_t = typename Json::number_unsigned_t;  ///< SAX types
  using number_float_t = typename Json::number_float_t;        ///< SAX types
  using string_t = typename Json::string_t;                    ///< SAX types
  using binary_t = typename Json::binary_t;                    ///< SAX types

  /// What stopped the parse.
  enum class Stop { none, syntax, too_deep, duplicate };

  /// A builder over text whose reading progress is recorded in *cursor.
  JsonDocumentBuilder(std::string_view text, const char* const* cursor, int max_depth)
      : text_(text), cursor_(cursor), max_depth_(max_depth) {}

  bool null() override { return value(nullptr); }
  bool boolean(bool v) override { return value(v); }
  bool number_integer(number_integer_t v) override { return value(v); }
  bool number_unsigned(number_unsigned_t v) override { return value(v); }
  bool number_float(number_float_t v, const string_t&) override { return value(v); }
  bool string(string_t& v) override { return value(std::move(v)); }
  bool binary(binary_t& v) override { return value(Json::binary(std::move(v))); }
  bool start_object(std::size_t) override { return open(Json::value_t::object); }
  bool start_array(std::size_t) override { return open(Json::value_t::array); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }

  bool key(string_t& k) override {
    Frame& f = frames_.back();
    // The key's closing quote is the last byte read.
    const std::size_t close_quote = consumed() - 1;
    const std::size_t open_quote = opening_quote(close_quote);
    const auto ins = f.keys.emplace(k, open_quote);
    if (!ins.second) {
      stop = Stop::duplicate;
      byte = open_quote;
      first_byte = ins.first->second;
      duplicate_key = k;
      duplicate_object = path_of_open_object();
      return false;
    }
    f.key = k;
    // The key is new in this object (checked above): add it without the
    // object's own search, which is linear for ordered_json.
    using Object = typename Json::object_t;
    Object& obj = f.value->template get_ref<Object&>();
    if constexpr (appends_members<Object>::value) {
      obj.emplace_back(k, Json());
      object_element_ = &obj.back().second;
    } else {
      object_element_ = &obj.emplace(k, Json()).first->second;
    }
    return true;
  }

  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    stop = Stop::syntax;
    id = ex.id;
    byte = position;
    token = last_token;
    what = ex.what();
    return false;
  }

  Json root;                   ///< the document (complete when stop == Stop::none)
  Stop stop = Stop::none;      ///< what stopped the parse
  int id = 0;                  ///< nlohmann's error id of a syntax error
  std::size_t byte = 0;        ///< syntax: nlohmann's position; else the offending byte
  std::size_t first_byte = 0;  ///< duplicate: offset of the first occurrence of the key
  std::string token;           ///< syntax: the last token read
  std::string what;            ///< syntax: nlohmann's message
  std::string duplicate_key;   ///< duplicate: the key
  JsonPath duplicate_object;   ///< duplicate: the path of the object holding it

 private:
  struct Frame {
    Json* value = nullptr;
    std::size_t count = 0;                              // array: elements started so far
    std::string key;                                    // object: the key of the member being read
    std::unordered_map<std::string, std::size_t> keys;  // object: key -> offset of its quote
  };

  std::size_t consumed() const { return static_cast<std::size_t>(*cursor_ - text_.data()); }

  // The opening quote of the string whose closing quote is at `close`: the
  // nearest '"' before it that is not escaped (inside a string every '"' is
  // preceded by an odd number of backslashes).
  std::size_t opening_quote(std::size_t close) const {
    std::size_t i = close;
    while (i > 0) {
      --i;
      if (text_[i] != '"') continue;
      std::size_t slashes = 0;
      while (i >= slashes + 1 && text_[i - slashes - 1] == '\\') ++slashes;
      if (slashes % 2 == 0) return i;
    }
    return 0;
  }

  JsonPath path_of_open_object() const {
    JsonPath p;
    for (std::size_t i = 0; i + 1 < frames_.size(); ++i) {
      const Frame& f = frames_[i];
      if (f.value->is_array())
        p.push_back({std::string(), static_cast<long>(f.count) - 1});
      else
        p.push_back({f.key, -1});
    }
    return p;
  }

  // Places a new value in the document; returns it.
  template <typename V>
  Json* place(V&& v) {
    if (frames_.empty()) {
      root = Json(std::forward<V>(v));
      return &root;
    }
    Frame& f = frames_.back();
    if (f.value->is_array()) {
      ++f.count;
      f.value->emplace_back(std::forward<V>(v));
      return &f.value->back();
    }
    *object_element_ = Json(std::forward<V>(v));
    return object_element_;
  }

  template <typename V>
  bool value(V&& v) {
    place(std::forward<V>(v));
    return true;
  }

  bool open(typename Json::value_t type) {
    if (static_cast<int>(frames_.size()) >= max_depth_) {
      stop = Stop::too_deep;
      byte = consumed() - 1;  // the '[' or '{' just read
      return false;
    }
    Json* v = place(type);
    Frame f;
    f.value = v;
    frames_.push_back(std::move(f));
    return true;
  }

  bool close() {
    frames_.pop_back();
    return true;
  }

  std::string_view text_;
  const char* const* cursor_;
  int max_depth_;
  std::vector<Frame> frames_;
  Json* object_element_ = nullptr;
};

/// Parses a JSON document (text without its BOM) into Json (nlohmann::json, or
/// nlohmann::ordered_json to keep the file's key order). Every rejection is an
/// ErrorCode::parse error starting with "source:line:column: ":
/// "JSON syntax error: reason"; "path: duplicate key \"k\" (first given at
/// line L, column C)" (or what `namer` calls it), pointing at the second
/// occurrence; "nesting deeper than 64 levels of arrays and objects", pointing
/// at the bracket that opens level 65.
template <typename Json = nlohmann::json>
Result<Json> parse_json_document(std::string_view text, const std::string& source_name,
                                 JsonDuplicateNamer namer = nullptr,
                                 int max_depth = kMaxJsonDepth) {
  const char* cursor = text.data();
  JsonDocumentBuilder<Json> b(text, &cursor, max_depth);
  try {
    Json::sax_parse(CountingCharIterator(text.data(), &cursor),
                    CountingCharIterator(text.data() + text.size(), &cursor), &b);
  } catch (const std::exception& e) {  // std::bad_alloc; nlohmann reports by parse_error
    return make_error(ErrorCode::parse, source_name + ": cannot parse the JSON text: " + e.what());
  }
  using Stop = typename JsonDocumentBuilder<Json>::Stop;
  switch (b.stop) {
    case Stop::none: return std::move(b.root);
    case Stop::too_deep:
      return make_error(ErrorCode::parse, source_location(source_name, text, b.byte) +
                                              "nesting deeper than " + std::to_string(max_depth) +
                                              " levels of arrays and objects");
    case Stop::duplicate: {
      const TextPosition first = position_of_offset(text, b.first_byte);
      const JsonPath member = json_path_key(b.duplicate_object, b.duplicate_key);
      const std::string what = namer ? namer(b.duplicate_object, b.duplicate_key)
                                     : "duplicate key \"" + b.duplicate_key + "\"";
      return make_error(ErrorCode::parse,
                        source_location(source_name, text, b.byte) + json_path_string(member) +
                            ": " + what + " (first given at line " + std::to_string(first.line) +
                            ", column " + std::to_string(first.column) + ")");
    }
    case Stop::syntax: break;
  }
  // Syntax errors report the number of bytes read: point at the last one
  // read (or at the end of the text); out_of_range (a number too large for
  // a double) reports the position after the number: point at its start.
  std::size_t offset = b.byte >= text.size() ? text.size() : b.byte > 0 ? b.byte - 1 : 0;
  std::string reason = strip_nlohmann_prefix(b.what);
  if (b.id == 406) {
    offset = b.byte >= b.token.size() ? b.byte - b.token.size() : 0;
    reason = "number " + b.token + " is out of the range of a double (not finite)";
  }
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    offset = text.size();
    reason = "empty file: expected a JSON object";
  }
  return make_error(ErrorCode::parse,
                    source_location(source_name, text, offset) + "JSON syntax error: " + reason);
}

/// Finds the byte offsets of values in a JSON text that parse_json_document()
/// accepted (well formed, no duplicate keys, bounded depth), for the error
/// messages of the readers. Keys are compared after decoding their escapes.
class JsonLocator {
 public:
  /// A locator over text (without its BOM).
  explicit JsonLocator(std::string_view text) : t_(text) {}

  /// Offset of the value at `path`; of the deepest existing prefix when the
  /// path does not exist all the way.
  std::size_t locate(const JsonPath& path) const {
    std::size_t pos = ws(0);
    for (const auto& step : path) {
      if (pos >= t_.size()) return pos;
      std::size_t found = std::string_view::npos;
      if (step.index < 0) {
        if (t_[pos] != '{') return pos;
        std::size_t i = ws(pos + 1);
        while (i < t_.size() && t_[i] == '"') {
          const std::size_t key_end = skip_string(i);
          const bool match = decode(i + 1, key_end - 1) == step.key;
          i = ws(key_end);
          if (i < t_.size() && t_[i] == ':') i = ws(i + 1);
          if (match) {
            found = i;
            break;
          }
          i = ws(skip_value(i));
          if (i < t_.size() && t_[i] == ',') i = ws(i + 1);
        }
      } else {
        if (t_[pos] != '[') return pos;
        std::size_t i = ws(pos + 1);
        long k = 0;
        while (i < t_.size() && t_[i] != ']') {
          if (k == step.index) {
            found = i;
            break;
          }
          i = ws(skip_value(i));
          if (i < t_.size() && t_[i] == ',') i = ws(i + 1);
          ++k;
        }
      }
      if (found == std::string_view::npos) return pos;
      pos = found;
    }
    return pos;
  }

 private:
  static bool is_ws(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
  std::size_t ws(std::size_t i) const {
    while (i < t_.size() && is_ws(t_[i])) ++i;
    return i;
  }
  // i at the opening quote; returns the offset after the closing quote.
  std::size_t skip_string(std::size_t i) const {
    ++i;
    while (i < t_.size() && t_[i] != '"') i += t_[i] == '\\' ? 2 : 1;
    return i < t_.size() ? i + 1 : t_.size();
  }
  std::size_t skip_value(std::size_t i) const {
    if (i >= t_.size()) return i;
    const char c = t_[i];
    if (c == '"') return skip_string(i);
    if (c == '{' || c == '[') {
      int depth = 0;
      while (i < t_.size()) {
        const char d = t_[i];
        if (d == '"') {
          i = skip_string(i);
          continue;
        }
        if (d == '{' || d == '[') ++depth;
        if (d == '}' || d == ']') {
          if (--depth == 0) return i + 1;
        }
        ++i;
      }
      return i;
    }
    while (i < t_.size() && !is_ws(t_[i]) && t_[i] != ',' && t_[i] != ']' && t_[i] != '}') ++i;
    return i;
  }
  std::uint32_t hex4(std::size_t i) const {
    std::uint32_t v = 0;
    for (std::size_t k = i; k < i + 4 && k < t_.size(); ++k) {
      const char c = t_[k];
      v <<= 4;
      if (c >= '0' && c <= '9')
        v |= static_cast<std::uint32_t>(c - '0');
      else if (c >= 'a' && c <= 'f')
        v |= static_cast<std::uint32_t>(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F')
        v |= static_cast<std::uint32_t>(c - 'A' + 10);
    }
    return v;
  }
  static void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  // Decodes the string whose content is [b, e) as nlohmann does.
  std::string decode(std::size_t b, std::size_t e) const {
    std::string k;
    for (std::size_t i = b; i < e; ++i) {
      if (t_[i] != '\\' || i + 1 >= e) {
        k += t_[i];
        continue;
      }
      const char n = t_[++i];
      switch (n) {
        case 'n': k += '\n'; break;
        case 't': k += '\t'; break;
        case 'r': k += '\r'; break;
        case 'b': k += '\b'; break;
        case 'f': k += '\f'; break;
        case 'u': {
          std::uint32_t cp = hex4(i + 1);
          i += 4;
          if (cp >= 0xD800 && cp <= 0xDBFF && i + 6 < e && t_[i + 1] == '\\' && t_[i + 2] == 'u') {
            const std::uint32_t lo = hex4(i + 3);
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
            i += 6;
          }
          append_utf8(k, cp);
          break;
        }
        default: k += n; break;  // \" \\ \/
      }
    }
    return k;
  }

  std::string_view t_;
};

}  // namespace imucal::detail
