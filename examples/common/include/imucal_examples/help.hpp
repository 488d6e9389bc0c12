/// @file help.hpp
/// @brief The --help of the example tools (`imucal`, `imucal-ble`): every option's
///        default at the end of its description, and the exit codes as footer.
#pragma once

#include <CLI/CLI.hpp>

namespace imucal::examples {

/// Prepares the --help of `app` and of its subcommands (at any depth): every option that
/// takes a value and is not required shows its default at the end of its description,
/// "[default: 0.5]" (captured from the bound variable unless the command set default_str()
/// in words, e.g. "auto" or "from the file"; "none" when there is nothing to show or the
/// option repeats), the type without the checks every number has, and the exit codes
/// (exit_codes_help()) are the footer. Run once after all options are added, before parsing.
/// @param app the application
void prepare_help(CLI::App& app);

}  // namespace imucal::examples
