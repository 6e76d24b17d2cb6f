// Test helper: a scratch directory that belongs to the running test alone.
//
// ctest runs every discovered test in a process of its own, two or more at once (scripts/test.sh
// passes -j). Two tests of one program that write the same path under FORCECAP_TEST_TMP can
// therefore overwrite each other's files while they run: a fixed name such as "video" is safe only
// for a program with one test. This directory is named by the test's suite and name, so no two
// tests share it.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace forcecap::testing {

// FORCECAP_TEST_TMP / area / "<suite>.<test>", created (and emptied first when `fresh`).
inline std::filesystem::path test_scratch_dir(const std::string& area, bool fresh = true) {
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  if (info == nullptr) throw std::logic_error("test_scratch_dir: called outside a running test");
  std::string name = std::string(info->test_suite_name()) + "." + info->name();
  std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests have slashes
  const std::filesystem::path dir = std::filesystem::path(FORCECAP_TEST_TMP) / area / name;
  if (fresh) std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace forcecap::testing
