// Internal JSON helpers shared by the readers of JSON files (calibration files,
// placement models). Not installed; only src/ includes it (nlohmann is private).
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

namespace imucal::detail {

/// A SAX handler that accepts everything and records the first syntax error
/// with its byte position, so errors can be reported as line:column.
class JsonSyntaxCheck final : public nlohmann::json_sax<nlohmann::json> {
 public:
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

}  // namespace imucal::detail
