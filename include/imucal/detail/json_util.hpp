// Internal JSON helpers shared by the readers of JSON files (calibration files,
// placement models). Not installed; only src/ includes it (nlohmann is private).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "imucal/detail/file_util.hpp"
#include "imucal/result.hpp"

namespace imucal::detail {

/// "source:line:column: " of a byte offset into text.
inline std::string source_location(const std::string& source, std::string_view text,
                                   std::size_t offset) {
  const TextPosition p = position_of_offset(text, offset);
  return source + ":" + std::to_string(p.line) + ":" + std::to_string(p.column) + ": ";
}

/// A SAX handler that accepts everything and records the first syntax error
/// with its byte position, so errors can be reported as line:column.
/// Json: nlohmann::json or nlohmann::ordered_json.
template <typename Json>
class JsonSyntaxCheck final : public nlohmann::json_sax<Json> {
 public:
  using number_integer_t = typename Json::number_integer_t;
  using number_unsigned_t = typename Json::number_unsigned_t;
  using number_float_t = typename Json::number_float_t;
  using string_t = typename Json::string_t;
  using binary_t = typename Json::binary_t;

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t position, const std::string& last_token,
                   const nlohmann::detail::exception& ex) override {
    failed = true;
    id = ex.id;
    byte = position;
    token = last_token;
    what = ex.what();
    return false;
  }

  bool failed = false;
  int id = 0;
  std::size_t byte = 0;
  std::string token;
  std::string what;
};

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

/// Parses a JSON document (text without its BOM) into Json (nlohmann::json, or
/// nlohmann::ordered_json to keep the file's key order). A syntax error is
/// reported as ErrorCode::parse with "source:line:column: JSON syntax error: reason".
template <typename Json = nlohmann::json>
Result<Json> parse_json_document(std::string_view text, const std::string& source_name) {
  JsonSyntaxCheck<Json> check;
  Json::sax_parse(text.begin(), text.end(), &check);
  if (check.failed) {
    // Syntax errors report the number of bytes read: point at the last one
    // read (or at the end of the text); out_of_range (a number too large for
    // a double) reports the position after the number: point at its start.
    std::size_t offset = check.byte >= text.size() ? text.size()
                         : check.byte > 0          ? check.byte - 1
                                                   : 0;
    std::string reason = strip_nlohmann_prefix(check.what);
    if (check.id == 406) {
      offset = check.byte >= check.token.size() ? check.byte - check.token.size() : 0;
      reason = "number " + check.token + " is out of the range of a double (not finite)";
    }
    if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) {
      offset = text.size();
      reason = "empty file: expected a JSON object";
    }
    return make_error(ErrorCode::parse,
                      source_location(source_name, text, offset) + "JSON syntax error: " + reason);
  }
  try {
    return Json::parse(text.begin(), text.end());
  } catch (const typename Json::exception& e) {  // not expected after the SAX check
    return make_error(ErrorCode::parse,
                      source_name + ": JSON error: " + strip_nlohmann_prefix(e.what()));
  }
}

}  // namespace imucal::detail
