// The one error builder of the library's sources (src/core/error.hpp).
#include <gtest/gtest.h>

#include <string>

#include "core/error.hpp"

namespace imucal {
namespace {

TEST(ErrorBuilder, PrefixesTheOriginAndFormatsTheValues) {
  const Error e = detail::fail(ErrorCode::degenerate, "fit_ellipsoid",
                               "%zu samples, at least %d needed (%.2f)", std::size_t{7}, 9, 0.125);
  EXPECT_EQ(e.code, ErrorCode::degenerate);
  EXPECT_EQ(e.message, "fit_ellipsoid: 7 samples, at least 9 needed (0.12)");
}

TEST(ErrorBuilder, AnOriginBuiltAtRunTimeAndNoOrigin) {
  const std::string where = "cal.json:3:7";
  EXPECT_EQ(detail::fail(ErrorCode::parse, where, "unknown key '%s'", "bias_g").message,
            "cal.json:3:7: unknown key 'bias_g'");
  EXPECT_EQ(detail::fail(ErrorCode::io, nullptr, "no %s", "file").message, "no file");
  EXPECT_EQ(detail::fail(ErrorCode::io, "", "no %s", "file").message, "no file");
}

TEST(ErrorBuilder, MessagesLongerThanTheStackBufferAreWhole) {
  const std::string long_value(1000, 'v');
  const Error e = detail::fail(ErrorCode::invalid_argument, "f", "[%s] %d", long_value.c_str(), 42);
  EXPECT_EQ(e.message, "f: [" + long_value + "] 42");
  EXPECT_EQ(detail::format("%s|%s", long_value.c_str(), long_value.c_str()),
            long_value + "|" + long_value);
}

}  // namespace
}  // namespace imucal
