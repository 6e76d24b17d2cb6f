#include "recon/contract/csv.h"

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "tests/recon/contract/contract_test_util.h"

namespace forcecap {
namespace {

using contract_test::error_of;

double parse_back(const std::string& s) {
  double v = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_EQ(r.ec, std::errc()) << s;
  EXPECT_EQ(r.ptr, s.data() + s.size()) << s;
  return v;
}

TEST(CsvFormat, RandomBitPatternsRoundTripExactlyAndShortest) {
  // every finite double, drawn as a random bit pattern, reads back to the same bits, and its text
  // is never longer than the 17 significant digits of printf
  std::mt19937_64 rng(20261212);
  std::size_t total_len = 0, total_printf = 0;
  int tested = 0;
  while (tested < 200000) {
    const double v = std::bit_cast<double>(rng());
    if (!std::isfinite(v)) continue;
    const std::string s = format_double(v);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(parse_back(s)), std::bit_cast<std::uint64_t>(v)) << s;
    char buf[64];
    const int n = std::snprintf(buf, sizeof(buf), "%.17g", v);
    ASSERT_LE(s.size(), static_cast<std::size_t>(n)) << s << " vs " << buf;
    total_len += s.size();
    total_printf += static_cast<std::size_t>(n);
    ++tested;
  }
  // shortest round-trip text is measurably shorter than fixed 17 digits on average
  EXPECT_LT(total_len, total_printf);
}

TEST(CsvFormat, SpecialValues) {
  EXPECT_EQ(format_double(0.1), "0.1");
  EXPECT_EQ(format_double(-0.0), "-0");
  EXPECT_TRUE(std::signbit(parse_back(format_double(-0.0))));
  EXPECT_EQ(format_double(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(format_double(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(format_double(std::numeric_limits<double>::quiet_NaN()), "nan");
  const double denorm = std::numeric_limits<double>::denorm_min();
  EXPECT_EQ(parse_back(format_double(denorm)), denorm);
  EXPECT_EQ(parse_back(format_double(std::numeric_limits<double>::max())),
            std::numeric_limits<double>::max());
}

TEST(CsvFormat, QuoteFieldEscapesAndClips) {
  EXPECT_EQ(quote_field("abc"), "'abc'");
  EXPECT_EQ(quote_field(std::string("a\nb\0", 4)), "'a\\x0Ab\\x00'");
  EXPECT_EQ(quote_field(std::string(50, 'x')), "'" + std::string(40, 'x') + "'...");
}

TEST(CsvWriter, WritesHeaderAndRows) {
  CsvWriter w({"t", "n", "v"});
  w.add(0.5);
  w.add_int(-3);
  w.add(1e-7);
  w.end_row();
  EXPECT_EQ(w.text(), "t,n,v\n0.5,-3,1e-07\n");
  w.add(1.0);
  EXPECT_EQ(w.take(), "t,n,v\n0.5,-3,1e-07\n");  // the unfinished row stays behind
  w.add_int(1);
  w.add(2.0);
  w.end_row();
  EXPECT_EQ(w.take(), "1,1,2\n");
  EXPECT_EQ(w.take(), "");
}

TEST(CsvReader, ReadsRowsAndLines) {
  CsvReader r("t,n,v\n0.5,-3,1e-07\r\n2,4,nan\n", "f.csv", {"t", "n", "v"});
  ASSERT_TRUE(r.next());
  EXPECT_EQ(r.line(), 2);
  EXPECT_EQ(r.time(0), 0.5);
  EXPECT_EQ(r.integer(1, -5, 5), -3);
  EXPECT_EQ(r.number(2), 1e-07);
  ASSERT_TRUE(r.next());
  EXPECT_EQ(r.line(), 3);
  EXPECT_TRUE(std::isnan(r.number(2)));
  EXPECT_FALSE(r.next());
  EXPECT_TRUE(r.warnings().empty());
}

TEST(CsvReader, HeaderErrorsNameTheFirstBadColumn) {
  const std::vector<std::string> cols = {"t", "a", "b"};
  SessionError e = error_of([&] { CsvReader("t,x,b\n", "h.csv", cols); });
  EXPECT_EQ(e.file(), "h.csv");
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.reason(), "header: column 2 is 'x', expected 'a'");
  EXPECT_STREQ(e.what(), "h.csv:1: header: column 2 is 'x', expected 'a'");

  e = error_of([&] { CsvReader("t,a\n", "h.csv", cols); });
  EXPECT_EQ(e.reason(), "header: missing column 3 'b'");
  e = error_of([&] { CsvReader("t,a,b,c\n", "h.csv", cols); });
  EXPECT_EQ(e.reason(), "header: unexpected extra column 4 'c'");
  e = error_of([&] { CsvReader("", "h.csv", cols); });
  EXPECT_EQ(e.line(), 1);
  EXPECT_EQ(e.reason(), "empty file: expected the header row 't,a,b'");
  e = error_of([&] { CsvReader("t, a,b\n", "h.csv", cols); });
  EXPECT_EQ(e.reason(), "header: column 2 is ' a', expected 'a'");
}

TEST(CsvReader, FieldErrorsNameLineColumnAndText) {
  const std::vector<std::string> cols = {"t", "a", "b"};
  auto first_row_error = [&](const std::string& row, auto&& use) {
    return error_of([&] {
      const std::string text = "t,a,b\n1,2,3\n" + row + "\n";
      CsvReader r(text, "f.csv", cols);
      ASSERT_TRUE(r.next());
      ASSERT_TRUE(r.next());
      use(r);
    });
  };
  auto numbers = [](const CsvReader& r) {
    r.time(0);
    r.number(1);
    r.number(2);
  };
  SessionError e = first_row_error("2,x7,3", numbers);
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.reason(), "column 'a': not a number: 'x7'");
  e = first_row_error("2,,3", numbers);
  EXPECT_EQ(e.reason(), "column 'a': empty field");
  e = first_row_error("2,1e999,3", numbers);
  EXPECT_EQ(e.reason(), "column 'a': number out of range '1e999'");
  e = first_row_error("2,+1,3", numbers);
  EXPECT_EQ(e.reason(), "column 'a': not a number: '+1'");
  e = first_row_error("2,1.5e,3", numbers);
  EXPECT_EQ(e.reason(), "column 'a': not a number: '1.5e'");
  e = first_row_error("nan,1,3", numbers);
  EXPECT_EQ(e.reason(), "column 't': timestamp is not finite: 'nan'");
  e = first_row_error("-inf,1,3", numbers);
  EXPECT_EQ(e.reason(), "column 't': timestamp is not finite: '-inf'");
  e = first_row_error("2,1.0,3", [](const CsvReader& r) { r.integer(1, 0, 1); });
  EXPECT_EQ(e.reason(), "column 'a': expected an integer in 0..1, found '1.0'");
  e = first_row_error("2,2,3", [](const CsvReader& r) { r.integer(1, 0, 1); });
  EXPECT_EQ(e.reason(), "column 'a': expected an integer in 0..1, found '2'");
}

TEST(CsvReader, RowShapeErrors) {
  const std::vector<std::string> cols = {"t", "a", "b"};
  auto shape_error = [&](const std::string& text) {
    return error_of([&] {
      CsvReader r(text, "f.csv", cols);
      while (r.next()) {
      }
    });
  };
  SessionError e = shape_error("t,a,b\n1,2\n");
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.reason(), "expected 3 fields, found 2");
  e = shape_error("t,a,b\n1,2,3\n1,2,3,4\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.reason(), "expected 3 fields, found 4");
  e = shape_error("t,a,b\n1,2,3\n\n2,3,4\n");
  EXPECT_EQ(e.line(), 3);
  EXPECT_EQ(e.reason(), "empty line");
  // an unterminated last line with too many fields is not a truncation
  e = shape_error("t,a,b\n1,2,3,4");
  EXPECT_EQ(e.reason(), "expected 3 fields, found 4");
}

TEST(CsvReader, TruncatedLastLineIsDroppedWithWarning) {
  const std::vector<std::string> cols = {"t", "a", "b"};
  for (const std::string tail : {"2,3", "2,3,", "2", "2,3,4e", "2,3,-"}) {
    const std::string text = "t,a,b\n1,2,3\n" + tail;
    CsvReader r(text, "f.csv", cols);
    ASSERT_TRUE(r.next());
    EXPECT_FALSE(r.next()) << tail;
    ASSERT_EQ(r.warnings().size(), 1u) << tail;
    EXPECT_EQ(r.warnings()[0].file, "f.csv");
    EXPECT_EQ(r.warnings()[0].line, 3);
    EXPECT_NE(r.warnings()[0].reason.find("truncated last line dropped"), std::string::npos);
  }
  // a whole unterminated last line is kept
  CsvReader r("t,a,b\n1,2,3\n2,3,4", "f.csv", cols);
  ASSERT_TRUE(r.next());
  ASSERT_TRUE(r.next());
  EXPECT_EQ(r.number(2), 4.0);
  EXPECT_FALSE(r.next());
  EXPECT_TRUE(r.warnings().empty());
}

}  // namespace
}  // namespace forcecap
