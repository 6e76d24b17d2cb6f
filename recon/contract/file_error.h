// The one error type for bad input files: names the file, the 1-based line (0 when the problem
// is not on one line) and the reason. what() reads "FILE:LINE: REASON".
#pragma once

#include <stdexcept>
#include <string>

namespace forcecap {

class FileError : public std::runtime_error {
 public:
  FileError(std::string file, int line, std::string reason);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& reason() const { return reason_; }

 private:
  std::string file_;
  int line_;
  std::string reason_;
};

}  // namespace forcecap
