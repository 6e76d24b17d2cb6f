#include "recon/contract/file_error.h"

#include <utility>

namespace forcecap {

FileError::FileError(std::string file, int line, std::string reason)
    : std::runtime_error(file + ":" + std::to_string(line) + ": " + reason),
      file_(std::move(file)),
      line_(line),
      reason_(std::move(reason)) {}

}  // namespace forcecap
