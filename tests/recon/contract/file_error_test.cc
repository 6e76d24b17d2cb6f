// FileError (recon/contract/file_error.h): what() reads "FILE:LINE: REASON" and each part is kept.
#include "recon/contract/file_error.h"

#include <string>

#include <gtest/gtest.h>

namespace forcecap {
namespace {

TEST(FileError, NamesFileLineAndReason) {
  const FileError e("dir/boards.csv", 12, "expected 6 fields, found 5");
  EXPECT_EQ(e.file(), "dir/boards.csv");
  EXPECT_EQ(e.line(), 12);
  EXPECT_EQ(e.reason(), "expected 6 fields, found 5");
  EXPECT_EQ(std::string(e.what()), "dir/boards.csv:12: expected 6 fields, found 5");
}

TEST(FileError, LineZeroWhenNotOnALine) {
  const FileError e("session.json", 0, "missing");
  EXPECT_EQ(std::string(e.what()), "session.json:0: missing");
}

}  // namespace
}  // namespace forcecap
