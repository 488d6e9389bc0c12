/// @file io/output_fault.hpp
/// @brief Private: fault injection into OutputFile for the tests of its failure paths.
#pragma once

namespace imucal::detail {

/// Fault injection for tests of the failure paths (running as root, file
/// permissions cannot make a write fail).
enum class OutputFault {
  none,         ///< no fault
  create_temp,  ///< creating the temporary file fails with the given errno
  write,        ///< the next write fails with the given errno
  rename,       ///< the final rename fails with the given errno
};
/// Makes the next matching step of an OutputFile fail with `err` (once).
/// @param fault the step; OutputFault::none clears a pending fault.
/// @param err the errno to report.
void inject_output_fault(OutputFault fault, int err);

}  // namespace imucal::detail
