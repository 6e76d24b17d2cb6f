// The subcommands' shared argument parser (app/cli.h).
#include "app/cli.h"

#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace forcecap::app {
namespace {

struct Parsed {
  std::optional<int> code;
  std::string out, method;
  std::filesystem::path models;
  bool flag = false;
  double rate = 100;
  int jobs = 0;
  bool help = false;
  std::vector<std::string> positional;
};

Parsed parse(const std::vector<std::string>& args) {
  Parsed p;
  p.code = parse_cli("test", args,
                     {{{"-o", "--out"}, "a directory", store_to(&p.out)},
                      {{"--method"}, "a method string", store_to(&p.method)},
                      {{"--models"}, "a directory", store_to(&p.models)},
                      {{"--flag"}, "", set_flag(&p.flag)},
                      {{"--rate"}, "a number", [&p](const std::string& v) { return parse_number("--rate", v, &p.rate); }},
                      {{"--jobs"}, "a number", [&p](const std::string& v) { return parse_number("--jobs", v, &p.jobs); }}},
                     [&p] { p.help = true; }, &p.positional);
  return p;
}

TEST(Cli, OptionsFlagsAndPositionalsInOrder) {
  const Parsed p = parse({"a", "-o", "dir", "--flag", "b", "--rate", "2.5e1", "--models", "m", "--jobs", "3"});
  EXPECT_FALSE(p.code.has_value());
  EXPECT_EQ(p.out, "dir");
  EXPECT_TRUE(p.flag);
  EXPECT_DOUBLE_EQ(p.rate, 25.0);
  EXPECT_EQ(p.jobs, 3);
  EXPECT_EQ(p.models, std::filesystem::path("m"));
  EXPECT_EQ(p.positional, (std::vector<std::string>{"a", "b"}));
  // the later spelling wins, and "--out" is "-o"
  EXPECT_EQ(parse({"-o", "x", "--out", "y"}).out, "y");
  // a value that looks like an option is still the value
  EXPECT_EQ(parse({"--method", "-weird"}).method, "-weird");
}

TEST(Cli, HelpStopsWithZero) {
  const Parsed p = parse({"--rate", "3", "-h", "--bogus"});
  ASSERT_TRUE(p.code.has_value());
  EXPECT_EQ(*p.code, 0);
  EXPECT_TRUE(p.help);
  EXPECT_EQ(*parse({"--help"}).code, 0);
}

TEST(Cli, UsageErrorsEndWithTwo) {
  ::testing::internal::CaptureStderr();
  const Parsed unknown = parse({"--bogus"});
  const Parsed missing = parse({"--out"});
  const Parsed nan = parse({"--rate", "fast"});
  const Parsed partial = parse({"--rate", "3x"});
  const Parsed inf = parse({"--rate", "inf"});
  const Parsed frac = parse({"--jobs", "2.5"});
  const Parsed big = parse({"--jobs", "99999999999"});
  const std::string err = ::testing::internal::GetCapturedStderr();
  for (const Parsed* p : {&unknown, &missing, &nan, &partial, &inf, &frac, &big}) {
    ASSERT_TRUE(p->code.has_value());
    EXPECT_EQ(*p->code, 2);
    EXPECT_FALSE(p->help);
  }
  EXPECT_NE(err.find("forcecap test: unknown option '--bogus' (see --help)"), std::string::npos) << err;
  EXPECT_NE(err.find("forcecap test: --out needs a directory"), std::string::npos) << err;
  EXPECT_NE(err.find("--rate: not a number: fast"), std::string::npos) << err;
  EXPECT_NE(err.find("--rate: not a number: 3x"), std::string::npos) << err;
  EXPECT_NE(err.find("--rate: not a number: inf"), std::string::npos) << err;
  EXPECT_NE(err.find("--jobs: not an integer: 2.5"), std::string::npos) << err;
  EXPECT_NE(err.find("--jobs: out of range: 99999999999"), std::string::npos) << err;
  // the value stays at its default after a bad number
  EXPECT_DOUBLE_EQ(nan.rate, 100.0);
}

TEST(Cli, StoreNumberChecksItsRequirement) {
  int n = 7;
  const auto apply = store_number("--n", &n, +[](int v) { return v >= 1; }, ">= 1");
  EXPECT_EQ(apply("3"), "");
  EXPECT_EQ(n, 3);
  EXPECT_EQ(apply("0"), "--n must be >= 1");
  EXPECT_EQ(apply("x"), "--n: not an integer: x");
  double d = 0;
  EXPECT_EQ(store_number("--d", &d)("-2.5"), "");  // no requirement: any finite number
  EXPECT_DOUBLE_EQ(d, -2.5);
}

}  // namespace
}  // namespace forcecap::app
