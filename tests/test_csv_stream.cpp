// CsvStreamReader's row parsing (the one-pass path for common rows and the
// careful path for the rest must give the same values and texts), the text
// it keeps (CsvStreamOptions::keep_text) and append_csv_rows().
#include "imucal/csv_stream.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "io/csv_fields.hpp"
#include "io/file_util.hpp"

namespace imucal {
namespace {

std::uint64_t bits_of(double x) {
  std::uint64_t u = 0;
  std::memcpy(&u, &x, sizeof u);
  return u;
}

// All rows of a text through the reader, in chunks of `chunk` rows.
struct ReadAll {
  std::vector<double> t, accel, gyro;
  std::vector<std::vector<std::string>> text;
  std::string error;
};
ReadAll read_all(const std::string& text, CsvStreamOptions so, std::size_t chunk = 7) {
  ReadAll out;
  so.keep_text = true;
  auto r = CsvStreamReader::open_text(text, "mem.csv", so);
  if (!r) {
    out.error = r.error().message;
    return out;
  }
  CsvChunk c;
  for (;;) {
    auto got = r->read(c, chunk);
    if (!got) {
      out.error = got.error().message;
      return out;
    }
    if (*got == 0) break;
    for (std::size_t i = 0; i < c.size(); ++i) {
      out.t.push_back(c.t_s[i]);
      std::vector<std::string> row;
      for (std::size_t f = 0; f < c.fields_per_row; ++f) row.emplace_back(c.field(i, f));
      out.text.push_back(row);
    }
    out.accel.insert(out.accel.end(), c.accel.begin(), c.accel.end());
    out.gyro.insert(out.gyro.end(), c.gyro.begin(), c.gyro.end());
  }
  return out;
}

// A number field in one of the forms a file may hold it, and its value.
std::string number_field(std::mt19937_64& rng, double& value) {
  std::uniform_int_distribution<int> form(0, 11);
  std::uniform_real_distribution<double> u(-2000.0, 2000.0);
  const double x = u(rng);
  std::string s = detail::format_double(x);
  switch (form(rng)) {
    case 0: s = " " + s; break;
    case 1: s = s + "  "; break;
    case 2: s = "\"" + s + "\""; break;
    case 3: s = "' " + s + "'"; break;
    case 4:
      if (s[0] != '-') s = "+" + s;
      break;
    case 5: {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.6e", x);
      s = buf;
      break;
    }
    case 6: s = std::to_string(static_cast<long>(x)); break;
    case 7: s = "007"; break;
    case 8: s = ".5"; break;
    case 9: s = "5."; break;
    case 10: s = "-0"; break;
    default: break;
  }
  const std::string_view f = detail::unquote(detail::trim(s));
  EXPECT_EQ(detail::parse_double(f, value), detail::NumberParse::ok) << s;
  return s;
}

TEST(CsvStream, OnePassAndCarefulRowsGiveTheSameValuesAndTexts) {
  for (const char delim : {',', ';', '\t'}) {
    std::mt19937_64 rng(static_cast<unsigned>(delim));
    const std::string d(1, delim);
    std::string text = "seq" + d + "t" + d + "ax" + d + "ay" + d + "az" + d + "note" + d + "gx" +
                       d + "gy" + d + "gz\n";
    std::vector<double> want_accel, want_gyro, want_t;
    std::vector<std::vector<std::string>> want_text;
    for (int i = 0; i < 500; ++i) {
      std::vector<std::string> fields, texts;
      fields.push_back(i % 3 == 0 ? " 0" + std::to_string(i) : std::to_string(i));
      texts.emplace_back(detail::trim(fields.back()));
      const double t = 0.01 * i;
      fields.push_back(i % 5 == 0 ? "\"" + detail::format_double(t) + "\""
                                  : detail::format_double(t));
      texts.push_back(detail::format_double(t));
      want_t.push_back(t);
      for (int k = 0; k < 3; ++k) {
        double v = 0.0;
        fields.push_back(number_field(rng, v));
        texts.emplace_back(detail::unquote(detail::trim(fields.back())));
        want_accel.push_back(v);
      }
      fields.push_back(i % 7 == 0 ? "\"quoted note\"" : i % 2 ? " free text " : "");
      texts.emplace_back(detail::unquote(detail::trim(fields.back())));
      for (int k = 0; k < 3; ++k) {
        double v = 0.0;
        fields.push_back(number_field(rng, v));
        texts.emplace_back(detail::unquote(detail::trim(fields.back())));
        want_gyro.push_back(v);
      }
      for (std::size_t f = 0; f < fields.size(); ++f) text += (f ? d : "") + fields[f];
      text += i % 4 == 0 ? "\r\n" : "\n";
      want_text.push_back(texts);
    }
    const ReadAll got = read_all(text, {});
    ASSERT_EQ(got.error, "") << "delimiter " << int(delim);
    ASSERT_EQ(got.t.size(), want_t.size());
    for (std::size_t i = 0; i < want_accel.size(); ++i) {
      EXPECT_EQ(bits_of(got.accel[i]), bits_of(want_accel[i])) << i;
      EXPECT_EQ(bits_of(got.gyro[i]), bits_of(want_gyro[i])) << i;
    }
    for (std::size_t i = 0; i < want_t.size(); ++i)
      EXPECT_EQ(bits_of(got.t[i]), bits_of(want_t[i])) << i;
    EXPECT_EQ(got.text, want_text) << "delimiter " << int(delim);
  }
}

TEST(CsvStream, RowErrorsKeepTheirLineAndColumn) {
  const std::string head = "t,ax,ay,az\n0,0,0,1\n";
  struct Case {
    std::string row, message;
  };
  const Case cases[] = {
      {"0.01,0,1.5 x,1", "mem.csv:3:3: non-numeric value \"1.5 x\" in column 3 \"ay\""},
      {"0.01,0,,1", "mem.csv:3:3: empty field in column 3 \"ay\""},
      {"0.01,0,0,1,5", "mem.csv:3:5: ragged row: expected 4 fields, found 5"},
      {"0.01,0,0", "mem.csv:3:4: ragged row: expected 4 fields, found 3"},
      {"0.01,0,nan,1", "mem.csv:3:3: value \"nan\" is NaN in column 3 \"ay\""},
      {"0.01,0,1e999,1", "mem.csv:3:3: value \"1e999\" overflows a double (would be Inf)"},
      {"0.01,0,0x10,1", "mem.csv:3:3: non-numeric value \"0x10\" in column 3 \"ay\""},
      {"0.01,0,++1,1", "mem.csv:3:3: non-numeric value \"++1\" in column 3 \"ay\""},
      {"0,0,0,1", "mem.csv:3:1: timestamp 0 is not greater than the previous one, 0 (line 2)"},
  };
  for (const Case& c : cases) {
    const ReadAll got = read_all(head + c.row + "\n", {});
    EXPECT_EQ(got.error.substr(0, c.message.size()), c.message) << c.row;
  }
  // NaN and Inf in a sensor channel with allow_non_finite; a leading '+'
  CsvStreamOptions so;
  so.allow_non_finite = true;
  const ReadAll got = read_all(head + "0.01,nan,-inf,+2.5\n", so);
  ASSERT_EQ(got.error, "");
  ASSERT_EQ(got.accel.size(), 6u);
  EXPECT_TRUE(std::isnan(got.accel[3]));
  EXPECT_EQ(got.accel[4], -std::numeric_limits<double>::infinity());
  EXPECT_EQ(got.accel[5], 2.5);
}

TEST(CsvStream, KeptTextOfAHeaderlessFirstRowAndAcrossChunks) {
  CsvStreamOptions so;
  so.csv.columns = {"t", "ax", "ay", "az", "-"};
  std::string text;
  for (int i = 0; i < 20; ++i) text += std::to_string(i) + ",1,2,3,id" + std::to_string(i) + "\n";
  for (const std::size_t chunk : {std::size_t(1), std::size_t(3), std::size_t(4096)}) {
    const ReadAll got = read_all(text, so, chunk);
    ASSERT_EQ(got.error, "");
    ASSERT_EQ(got.text.size(), 20u);
    for (int i = 0; i < 20; ++i) {
      EXPECT_EQ(got.text[static_cast<std::size_t>(i)][0], std::to_string(i));
      EXPECT_EQ(got.text[static_cast<std::size_t>(i)][4], "id" + std::to_string(i));
    }
  }
}

TEST(CsvStream, AppendCsvRowsRoundTripsEveryDoubleAndQuotesText) {
  std::mt19937_64 rng(42);
  CsvChunk c;
  c.fields_per_row = 2;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    double x = 0.0;
    do {
      const std::uint64_t u = rng();
      std::memcpy(&x, &u, sizeof x);
    } while (!std::isfinite(x));
    c.t_s.push_back(i);
    for (int k = 0; k < 3; ++k) c.accel.push_back(k == 0 ? x : k == 1 ? 1.0 / (i + 1) : -x);
    const std::string note = i % 3 == 0 ? "a,b" : i % 3 == 1 ? "say \"hi\"" : "plain";
    c.text += std::to_string(i);
    c.field_end.push_back(c.text.size());
    c.text += note;
    c.field_end.push_back(c.text.size());
  }
  c.accel[4] = std::numeric_limits<double>::quiet_NaN();
  c.accel[5] = -std::numeric_limits<double>::infinity();
  using Src = CsvOutputColumn::Source;
  const std::vector<CsvOutputColumn> cols = {
      {Src::text, 0}, {Src::accel, 0}, {Src::accel, 1}, {Src::accel, 2}, {Src::text, 1}};
  std::string out = "head\n";
  append_csv_rows(c, cols, out);
  ASSERT_EQ(out.substr(0, 5), "head\n");
  std::size_t pos = 5;
  for (int i = 0; i < n; ++i) {
    const std::size_t nl = out.find('\n', pos);
    ASSERT_NE(nl, std::string::npos);
    const std::string line = out.substr(pos, nl - pos);
    pos = nl + 1;
    std::vector<std::string_view> f;
    const std::size_t q = line.find(",\"");
    detail::split_fields(std::string_view(line).substr(0, q == std::string::npos ? line.size() : q),
                         ',', f);
    ASSERT_GE(f.size(), 4u) << line;
    EXPECT_EQ(f[0], std::to_string(i));
    for (int k = 0; k < 3; ++k) {
      double v = 0.0;
      ASSERT_EQ(detail::parse_double(f[static_cast<std::size_t>(1 + k)], v),
                detail::NumberParse::ok)
          << line;
      const double want = c.accel[static_cast<std::size_t>(3 * i + k)];
      if (std::isnan(want))
        EXPECT_TRUE(std::isnan(v));
      else
        EXPECT_EQ(bits_of(v), bits_of(want)) << line;
    }
    const std::string tail = i % 3 == 0   ? ",\"a,b\""
                             : i % 3 == 1 ? ",\"say \"\"hi\"\"\""
                                          : ",plain";
    EXPECT_EQ(line.substr(line.size() - tail.size()), tail) << line;
  }
  EXPECT_EQ(pos, out.size());
}

}  // namespace
}  // namespace imucal
