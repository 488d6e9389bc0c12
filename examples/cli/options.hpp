// Number validators of the imucal tool's options: finite values only (CLI11's
// own ranges accept NaN and print their limits with 309 digits), ranges said
// in words, counts in plain decimal (CLI11 reads "-1" as a huge count and
// "010" as octal); and the check that an option given to a command is used by
// the method chosen.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <utility>
#include <vector>

namespace imucal::cli {

/// A finite number > 0.
CLI::Validator positive();
/// A finite number >= 0.
CLI::Validator non_negative();
/// A finite number from `lo` to `hi` (both included).
CLI::Validator in_range(double lo, double hi);
/// A whole number in plain decimal from `lo` to `hi`.
CLI::Validator count_in_range(unsigned long long lo, unsigned long long hi);

/// Adds to every floating-point option of `app` and its subcommands (at any
/// depth) the check that its value is a finite number, and to every unsigned
/// option the check that it is a plain decimal count; run once after all
/// options are added, before parsing.
void harden_number_options(CLI::App& app);

/// Which values of a method option use an option: {"--bias", {"gram-schmidt"}}.
using OptionUse = std::vector<std::pair<std::string, std::vector<std::string>>>;

/// The usage error for an option that was given but does nothing with the
/// chosen method, e.g. "--bias does nothing with --method six-position (only
/// gram-schmidt uses it); leave it out", or "" when every option given is used.
/// @param cmd the parsed subcommand.
/// @param method_option the option that chooses the method ("--method").
/// @param method its value.
/// @param use the table.
/// @param method_given whether `method_option` was given; when not (`method`
///        is the command's default), the error says so and which method to add:
///        "--sections goes with --method ferraris; without --method, imucal
///        calibrate uses gram-schmidt: add --method ferraris".
std::string unused_option_error(const CLI::App& cmd, const std::string& method_option,
                                const std::string& method, const OptionUse& use,
                                bool method_given = true);

}  // namespace imucal::cli
