#!/usr/bin/env bash
# Self-test of scripts/check_house.py on generated fixture trees: a tree with one long function
# and one long file must fail naming both (file and line); a clean tree with the constructs the
# scan must not mistake for long functions (brace-initialised members, lambdas, long tables, a
# function of exactly 120 lines, a long function under tests/, a test file whose helpers are all
# file-local) must pass. A test file with a helper outside an anonymous namespace must fail, naming
# each such helper and nothing else of the file; so must a file-local name that two test files of
# one area declare or that a test header of the area declares, a using-directive at namespace
# scope and a #define in a test file (each would break or silently change a unity source of the
# area's test files); so must a fuzz target including a project header whose own .cc is not in
# CMakeLists.txt's forcecap_fuzzed_sources (a header without a .cc needs none), a listed file that
# does not exist, and fuzz targets with no such list.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
script="$here/../../scripts/check_house.py"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "check_house_test: $*"; exit 1; }
# must_fail TREE WHAT: runs the check on TREE, which must fail (else "WHAT passed"); its output in $out
must_fail() {
  local rc
  set +e
  out=$(python3 "$script" "$1" 2>&1)
  rc=$?
  set -e
  [ "$rc" -ne 0 ] || fail "$2 passed"
}

# body_lines N: N lines of statements
body_lines() { for ((i = 0; i < $1; ++i)); do echo "  x += $i;  // { not a brace \"}\""; done; }

# --- a tree with violations
bad="$tmp/bad"
mkdir -p "$bad/recon/ik" "$bad/sim"
{
  echo '// a short function, then a long one'
  echo 'int short_one(int x) { return x; }'
  echo 'namespace forcecap {'
  echo 'int too_long(int x) {'
  body_lines 130
  echo '  return x;'
  echo '}'
  echo '}  // namespace forcecap'
} > "$bad/recon/ik/long_function.cc"
{
  echo '// a long lambda with no parameter list, called where it is defined'
  echo 'const int kValue = [] {'
  echo '  int x = 0;'
  body_lines 125
  echo '  return x;'
  echo '}();'
} > "$bad/recon/ik/long_lambda.cc"
{ for ((i = 0; i < 810; ++i)); do echo "// line $i"; done; } > "$bad/sim/long_file.h"
must_fail "$bad" "a tree with a long function and a long file"
grep -q "^recon/ik/long_function.cc:4: function 'too_long' is 133 lines" <<< "$out" ||
  fail "long function not named with file and line: $out"
grep -q "^sim/long_file.h:801: file has 810 lines" <<< "$out" || fail "long file not named: $out"
grep -q "^recon/ik/long_lambda.cc:2: function" <<< "$out" || fail "long lambda without parameters not named: $out"
[ "$(grep -c ': function \|: file has ' <<< "$out")" -eq 3 ] || fail "expected exactly 3 findings: $out"

# --- test files: helpers outside an anonymous namespace
mkdir -p "$bad/tests/recon"
{
  echo '#include <gtest/gtest.h>'
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo 'int file_local(int x) { return x; }'
  echo '}  // namespace'
  echo 'struct Shared {'
  echo '  int f() const { return 1; }'
  echo '};'
  echo 'inline int shared_helper(int x) { return x + 1; }'
  echo 'const double kShared = 2.0;'
  echo 'using Vec = int;'
  echo 'TEST(Suite, Name) { EXPECT_EQ(file_local(1), 1); }'
  echo '}  // namespace forcecap'
  echo 'extern "C" {'
  echo 'int c_helper(int x) { return x; }'
  echo '}'
  echo 'namespace forcecap::inline v1 {'
  echo 'int versioned(int x) { return x; }'
  echo '}'
} > "$bad/tests/recon/helpers_test.cc"
must_fail "$bad" "a test file with helpers outside an anonymous namespace"
for what in "6: 'struct Shared'" "9: 'inline int shared_helper(int x)'" "10: 'const double kShared = 2.0'" \
    "15: 'int c_helper(int x)'" "18: 'int versioned(int x)'"; do
  grep -q "^tests/recon/helpers_test.cc:$what is defined outside an anonymous namespace" <<< "$out" ||
    fail "test helper $what not named: $out"
done
[ "$(grep -c '^tests/recon/helpers_test.cc' <<< "$out")" -eq 5 ] || fail "expected exactly 5 test-file findings: $out"

# --- test files of one area: a file-local name declared by two of them, a using-directive
mkdir -p "$bad/tests/sim" "$bad/tests/hw"
{
  echo '#include <vector>'
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo 'constexpr double kStep = 0.1;'
  echo 'int helper(int x) { return x; }'
  echo 'int tool() { return 1; }'
  echo 'using std::vector;'
  echo '}  // namespace'
  echo '}  // namespace forcecap'
} > "$bad/tests/sim/a_test.cc"
{
  echo '#include <vector>'
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo 'constexpr double kStep = 0.2;'
  echo 'double helper(double x) { return x; }'
  echo 'using other::tool;'
  echo 'using std::vector;'
  echo 'using namespace other;'
  echo 'struct OwnName {};'
  echo '}  // namespace'
  echo '}  // namespace forcecap'
} > "$bad/tests/sim/b_test.cc"
cp "$bad/tests/sim/a_test.cc" "$bad/tests/hw/a_test.cc"  # another area: no clash
{
  echo '#pragma once'
  echo 'namespace forcecap::sim_test {'
  echo 'inline constexpr double kShared = 1.0;'
  echo 'inline int shared_helper(int x) { return x; }'
  echo '}  // namespace forcecap::sim_test'
} > "$bad/tests/sim/sim_test_util.h"
{
  echo '#include "tests/sim/sim_test_util.h"'
  echo '#define SQUARE(x) ((x) * (x))'
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo 'constexpr double kShared = 2.0;'
  echo 'using sim_test::shared_helper;'
  echo 'enum { kUnnamedEnumIsNoName = 1 };'
  echo 'struct Row { double area() const; };'
  echo 'double Row::area() const { return 1.0; }'
  echo '}  // namespace'
  echo '}  // namespace forcecap'
} > "$bad/tests/sim/c_test.cc"
{
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo 'enum { kUnnamed = 2 };'
  echo 'struct Table { double area() const; };'
  echo 'double Table::area() const { return 2.0; }'
  echo 'using forcecap::sim_test::shared_helper;'
  echo 'int kOne = 1, kStep = 3;'
  echo 'using Vec = double;'
  echo 'enum Mode { kUnnamedEnumIsNoName };'
  echo 'INSTANTIATE_TEST_SUITE_P(Each, Fixture, ::testing::Values(Case{1}, Case{2}));'
  echo '}  // namespace'
  echo '}  // namespace forcecap'
} > "$bad/tests/sim/d_test.cc"
{
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo 'using Vec = float;'
  echo 'INSTANTIATE_TEST_SUITE_P(Each, Fixture, ::testing::Values(Case{1}, Case{2}));'
  echo '}  // namespace'
  echo '}  // namespace forcecap'
} > "$bad/tests/sim/e_test.cc"
must_fail "$bad" "test files with clashing file-local names"
for what in "b_test.cc:4: 'kStep' is also declared file-locally in tests/sim/a_test.cc" \
    "b_test.cc:5: 'helper' is also declared file-locally in tests/sim/a_test.cc" \
    "b_test.cc:6: 'tool' is also declared file-locally in tests/sim/a_test.cc" \
    "b_test.cc:8: 'using namespace other' at namespace scope would reach the next test files" \
    "c_test.cc:2: a #define in a test file reaches the next test files" \
    "c_test.cc:5: 'kShared' is also declared in tests/sim/sim_test_util.h" \
    "d_test.cc:7: 'kStep' is also declared file-locally in tests/sim/a_test.cc" \
    "d_test.cc:9: 'kUnnamedEnumIsNoName' is also declared file-locally in tests/sim/c_test.cc" \
    "e_test.cc:3: 'Vec' is also declared file-locally in tests/sim/d_test.cc"; do
  grep -q "^tests/sim/$what" <<< "$out" || fail "unity clash $what not named: $out"
done
[ "$(grep -c '^tests/sim/\|^tests/hw/' <<< "$out")" -eq 9 ] ||
  fail "expected exactly 9 unity findings (the same using-declaration twice or written in full, a header's own name by a using-declaration, another area's names, two unnamed enums, members defined out of their classes, a macro's brace arguments, a name of its own pass): $out"

# --- a clean tree
good="$tmp/good"
mkdir -p "$good/recon" "$good/app" "$good/bench" "$good/recon/tests"
{
  echo '#include <vector>'
  echo '#define BLOCK(x) { x; }'
  echo 'namespace forcecap {'
  echo 'namespace {'
  echo '// a table at namespace scope is not a function, however long'
  echo 'const std::vector<int> kTable = {'
  for ((i = 0; i < 150; ++i)); do echo "    $i,"; done
  echo '};'
  echo 'const auto twice = [](int x) { return 2 * x; };'
  echo '}  // namespace'
  echo 'struct Stage {'
  echo '  Stage(int a, int b) : a_{a}, b_(b), v_{1, 2, 3} {'
  body_lines 100
  echo '  }'
  echo '  int get() const { return a_; }'
  echo '  int a_, b_;'
  echo '  std::vector<int> v_;'
  echo '};'
  echo 'const char* text = R"(a raw { string'
  for ((i = 0; i < 130; ++i)); do echo "  with { braces"; done
  echo ')";'
  echo 'int exactly_at_the_limit(int x) {'
  body_lines 117
  echo '  return x;'
  echo '}'
  echo 'int with_lambda(int x) {'
  echo '  auto f = [&](int y) {'
  body_lines 60
  echo '    return y;'
  echo '  };'
  body_lines 50
  echo '  return f(x);'
  echo '}'
  echo '}  // namespace forcecap'
} > "$good/recon/tricky.cc"
{
  echo 'int under_tests(int x) {'
  body_lines 200
  echo '}'
} > "$good/recon/tests/ignored.cc"
echo 'enum class Mode { kA, kB };' > "$good/app/mode.h"
mkdir -p "$good/tests/app"
{
  echo '#include <gtest/gtest.h>'
  echo 'namespace forcecap::app {'
  echo 'namespace {'
  echo 'struct Fixture : ::testing::Test { int x = 1; };'
  echo 'const char* kText = "} namespace {";'
  echo '}  // namespace'
  echo 'using std::vector;'
  echo 'static_assert(sizeof(int) >= 2);'
  echo 'TEST_F(Fixture, Name) { EXPECT_EQ(x, 1); }'
  echo 'TEST(Plain, Name) {'
  echo '  struct Local { int y = 2; };'
  echo '  EXPECT_EQ(Local{}.y, 2);'
  echo '}'
  echo 'INSTANTIATE_TEST_SUITE_P(Each, Fixture, ::testing::Values(1, 2));'
  echo '}  // namespace forcecap::app'
} > "$good/tests/app/clean_test.cc"
mkdir -p "$good/tests/fuzz"
echo 'int parse_mode(const char* text);' > "$good/app/parse_mode.h"
echo '#include "app/parse_mode.h"' > "$good/app/parse_mode.cc"
printf '#include "app/mode.h"\n#include "app/parse_mode.h"\n' > "$good/tests/fuzz/mode_fuzz.cc"
printf 'set(forcecap_fuzzed_sources\n  app/parse_mode.cc  # mode (a comment with a parenthesis)\n  app/mode_extra.cc)\n' > "$good/CMakeLists.txt"
echo 'int mode_extra();' > "$good/app/mode_extra.cc"
python3 "$script" "$good" > "$tmp/good.out" 2>&1 || fail "a clean tree failed: $(cat "$tmp/good.out")"

# --- a fuzz target whose parser is not instrumented
printf 'set(forcecap_fuzzed_sources\n  app/other.cc  # app/parse_mode.cc in a comment only\n)\n' > "$good/CMakeLists.txt"
must_fail "$good" "a fuzz target with an uninstrumented parser"
grep -q "^tests/fuzz/mode_fuzz.cc:2: app/parse_mode.cc, the included header's own source, is not in forcecap_fuzzed_sources" <<< "$out" ||
  fail "uninstrumented parser not named with file and line: $out"
grep -q "^CMakeLists.txt:1: forcecap_fuzzed_sources names app/other.cc, which does not exist" <<< "$out" ||
  fail "a listed file that does not exist not named: $out"
[ "$(grep -c 'forcecap_fuzzed_sources' <<< "$out")" -eq 2 ] || fail "expected exactly 2 fuzz findings: $out"
# --- fuzz targets and no list at all
echo 'project(fixture)' > "$good/CMakeLists.txt"
must_fail "$good" "fuzz targets without a forcecap_fuzzed_sources list"
grep -q "^CMakeLists.txt:1: no forcecap_fuzzed_sources list, and tests/fuzz has 1 fuzz targets" <<< "$out" ||
  fail "a missing list not named: $out"
echo "check_house_test: passed"
