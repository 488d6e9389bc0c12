// Number validators and method-option checks of the imucal tool (options.hpp).
#include "options.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>

#include "imucal_examples/common.hpp"

namespace imucal::cli {
namespace {

std::string num(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

// The text as a double, or NaN when it is no number.
double as_number(const std::string& s) {
  double v = 0.0;
  std::string t = s;
  while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
  std::size_t i = 0;
  while (i < t.size() && (t[i] == ' ' || t[i] == '\t')) ++i;
  if (i < t.size() && t[i] == '+') ++i;  // from_chars takes no sign '+'
  const char* first = t.data() + i;
  const char* last = t.data() + t.size();
  const auto [end, ec] = std::from_chars(first, last, v);
  if (first == last || ec != std::errc() || end != last) return std::nan("");
  return v;
}

CLI::Validator finite_where(const std::string& words, double lo, double hi, bool open_lo) {
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        const double v = as_number(in);
        if (!std::isfinite(v) || v < lo || v > hi || (open_lo && v == lo))
          return "'" + in + "' is not " + words;
        return std::string();
      },
      words);
}

}  // namespace

CLI::Validator positive() { return finite_where("a finite number > 0", 0.0, HUGE_VAL, true); }

CLI::Validator non_negative() { return finite_where("a finite number >= 0", 0.0, HUGE_VAL, false); }

CLI::Validator in_range(double lo, double hi) {
  return finite_where("a number from " + num(lo) + " to " + num(hi), lo, hi, false);
}

CLI::Validator count_in_range(unsigned long long lo, unsigned long long hi) {
  const std::string words =
      "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [=](std::string& in) -> std::string {
        unsigned long long v = 0;
        const char* b = in.data();
        const char* e = b + in.size();
        const bool digits = !in.empty() && in.find_first_not_of("0123456789") == std::string::npos;
        const auto r = std::from_chars(b, e, v, 10);
        if (!digits || r.ec != std::errc() || r.ptr != e || v < lo || v > hi)
          return "'" + in + "' is not " + words;
        in = std::to_string(v);  // CLI11 would read a leading 0 as octal
        return std::string();
      },
      words);
}

void harden_number_options(CLI::App& app) {
  const CLI::Validator finite = finite_where("a finite number", -HUGE_VAL, HUGE_VAL, false);
  const CLI::Validator count = count_in_range(0, ~0ULL);
  for (CLI::Option* o : app.get_options()) {
    std::string type = o->get_type_name();  // "FLOAT" or "FLOAT:<validator descriptions>"
    type = type.substr(0, type.find(':'));
    if (type == "FLOAT") o->check(finite);
    if (type == "UINT") o->transform(count);  // transform: it may rewrite "010" as "10"
  }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    harden_number_options(*sub);
}

std::string unused_option_error(const CLI::App& cmd, const std::string& method_option,
                                const std::string& method, const OptionUse& use,
                                bool method_given) {
  for (const auto& [opt, methods] : use) {
    if (cmd.count(opt) == 0) continue;
    bool used = false;
    std::string list;
    for (const std::string& m : methods) {
      used = used || m == method;
      list += (list.empty() ? "" : ", ") + m;
    }
    if (!used && !method_given) {
      std::string either;  // "ferraris" or "ferraris or multi-position"
      for (std::size_t k = 0; k < methods.size(); ++k)
        either += (k == 0 ? "" : k + 1 == methods.size() ? " or " : ", ") + methods[k];
      return opt + " goes with " + method_option + " " + either + "; without " + method_option +
             ", imucal " + cmd.get_name() + " uses " + method + ": give " + method_option + " " +
             (methods.size() == 1 ? methods[0] : "with one of them");
    }
    if (!used)
      return opt + " does nothing with " + method_option + " " + method + " (only " + list +
             (methods.size() == 1 ? " uses" : " use") + " it); leave it out";
  }
  return std::string();
}

}  // namespace imucal::cli
