// Text and JSON reports of the imucal tool.
#pragma once

#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "imucal/imucal.hpp"
#include "imucal_examples/common.hpp"

namespace imucal::cli {

/// The object every --json output of the tool is (README, "JSON output"; the
/// schemas in cmake/schema): {"command": command, "version": version_string()}
/// plus the keys of `j` (an object).
nlohmann::json with_envelope(nlohmann::json j, const std::string& command);
/// The name of an error code in --json errors (shared with imucal-ble).
using examples::error_code_name;
/// The --json error object {"command", "version", "error": {"code", "message"}},
/// `code` an error_code_name(), "usage" (bad command line) or "internal".
nlohmann::json json_error(const std::string& command, const std::string& code,
                          const std::string& message);

nlohmann::json to_json(const Vec3& v);
nlohmann::json to_json(const Mat3& m);
nlohmann::json to_json(const BlockStats& s);
nlohmann::json to_json(const TimingReport& t);
nlohmann::json to_json(const StillDetection& d);
nlohmann::json to_json(const TableProcedureResult& r, double gravity);

/// Recording summary: samples, channels, rate, duration, gaps.
void print_timing(std::ostream& os, const Recording& rec, const TimingReport& t);
/// As above for a recording read as a stream: its sample count and channel list ("accel, gyro").
void print_timing(std::ostream& os, std::size_t samples, const std::string& channels,
                  const TimingReport& t);
/// One block's statistics as a small table (rows mean, std, min, max, u_A, 2u_A, 3u_A).
void print_stats(std::ostream& os, const std::string& title, const BlockStats& s, int precision);
/// The still intervals found.
void print_detection(std::ostream& os, const StillDetection& d);
/// The before/after parameter table of the table procedure.
void print_table_procedure(std::ostream& os, const TableProcedureResult& r, double gravity);
/// A 3x3 matrix, indented.
void print_matrix(std::ostream& os, const std::string& title, const Mat3& m, int precision);

}  // namespace imucal::cli
