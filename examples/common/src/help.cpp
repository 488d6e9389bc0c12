// The --help of the example tools: CLI11's formatter with the default moved from after the
// type ("FLOAT=0.5") to the end of the description ("[default: 0.5]"), where a default in
// words reads as words.
#include "imucal_examples/help.hpp"

#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "imucal_examples/common.hpp"

namespace imucal::examples {
namespace {

class HelpFormatter : public CLI::Formatter {
 public:
  // The type and its limits, without the checks every number has (imucal's
  // harden_number_options(): "a finite number", a count "from 0 to 18446744073709551615")
  // next to the option's own.
  static std::string type_name(const CLI::Option& opt) {
    std::vector<std::string> parts;
    std::string t = opt.get_type_name();
    for (std::size_t at = 0;;) {
      const std::size_t colon = t.find(':', at);
      parts.push_back(t.substr(at, colon == std::string::npos ? std::string::npos : colon - at));
      if (colon == std::string::npos) break;
      at = colon + 1;
    }
    std::string out = parts[0];
    for (std::size_t k = 1; k < parts.size(); ++k) {
      const std::string& p = parts[k];
      if (p == "a whole number from 0 to " + std::to_string(~0ULL)) continue;
      if (p == "a finite number" && parts.size() > 2) continue;
      out += ":" + p;
    }
    return out;
  }

  std::string make_option_opts(const CLI::Option* opt) const override {
    std::stringstream out;
    if (!opt->get_option_text().empty()) return " " + opt->get_option_text();
    if (opt->get_type_size() != 0) {
      if (!opt->get_type_name().empty()) out << " " << get_label(type_name(*opt));
      if (opt->get_expected_max() == CLI::detail::expected_max_vector_size)
        out << " ...";
      else if (opt->get_expected_min() > 1)
        out << " x " << opt->get_expected();
      if (opt->get_required()) out << " " << get_label("REQUIRED");
    }
    if (!opt->get_envname().empty())
      out << " (" << get_label("Env") << ":" << opt->get_envname() << ")";
    if (!opt->get_needs().empty()) {
      out << " " << get_label("Needs") << ":";
      for (const CLI::Option* op : opt->get_needs()) out << " " << op->get_name();
    }
    if (!opt->get_excludes().empty()) {
      out << " " << get_label("Excludes") << ":";
      for (const CLI::Option* op : opt->get_excludes()) out << " " << op->get_name();
    }
    return out.str();
  }
  std::string make_option_desc(const CLI::Option* opt) const override {
    std::string d = opt->get_description();
    if (opt->get_type_size() != 0 && !opt->get_required())
      d += " [default: " + (opt->get_default_str().empty() ? "none" : opt->get_default_str()) + "]";
    return d;
  }
};

void prepare(CLI::App& app, const std::shared_ptr<CLI::FormatterBase>& fmt) {
  app.formatter(fmt);
  app.footer(exit_codes_help());
  for (CLI::Option* o : app.get_options())
    if (o->get_type_size() != 0 && o->get_default_str().empty()) {
      o->capture_default_str();
      if (o->get_default_str() == "[]") o->default_str("none");  // a repeatable option
    }
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) prepare(*sub, fmt);
}

}  // namespace

void prepare_help(CLI::App& app) { prepare(app, std::make_shared<HelpFormatter>()); }

}  // namespace imucal::examples
