#include "imucal/result.hpp"

#include "imucal/version.hpp"

namespace imucal {

const char* to_string(ErrorCode code) noexcept {
  switch (code) {
    case ErrorCode::ok: return "ok";
    case ErrorCode::invalid_argument: return "invalid argument";
    case ErrorCode::io: return "input/output error";
    case ErrorCode::parse: return "malformed input";
    case ErrorCode::degenerate: return "degenerate data";
    case ErrorCode::not_converged: return "solver did not converge";
    case ErrorCode::out_of_range: return "out of range";
    case ErrorCode::unsupported: return "unsupported";
  }
  return "unknown error";
}

#define IMUCAL_STR2(x) #x
#define IMUCAL_STR(x) IMUCAL_STR2(x)

const char* version_string() noexcept {
  return IMUCAL_STR(IMUCAL_VERSION_MAJOR) "." IMUCAL_STR(IMUCAL_VERSION_MINOR) "." IMUCAL_STR(
      IMUCAL_VERSION_PATCH);
}

int version_number() noexcept { return IMUCAL_VERSION_NUMBER; }

}  // namespace imucal
