#include "recon/contract/data_paths.h"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace forcecap {

std::filesystem::path data_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("FORCECAP_DATA_DIR"); env != nullptr && *env != '\0') {
    if (fs::is_directory(fs::path(env) / "models")) return env;
    throw std::runtime_error(std::string("FORCECAP_DATA_DIR=") + env + " has no models/ folder");
  }
  for (const char* dir : {FORCECAP_SOURCE_DATA_DIR, FORCECAP_INSTALL_DATA_DIR}) {
    if (fs::is_directory(fs::path(dir) / "models")) return dir;
  }
  throw std::runtime_error(std::string("forcecap data not found: looked in ") +
                           FORCECAP_SOURCE_DATA_DIR + " and " + FORCECAP_INSTALL_DATA_DIR +
                           "; set FORCECAP_DATA_DIR");
}

std::filesystem::path model_path(const std::filesystem::path& relative) {
  return data_dir() / "models" / relative;
}

}  // namespace forcecap
