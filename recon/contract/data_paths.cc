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

std::filesystem::path mocap_dir() {
  namespace fs = std::filesystem;
  if (const char* env = std::getenv("FORCECAP_MOCAP_DIR"); env != nullptr && *env != '\0') return env;
  return (data_dir() / ".." / "shared" / "mocap").lexically_normal();
}

std::filesystem::path require_mocap_dir() {
  namespace fs = std::filesystem;
  const fs::path dir = mocap_dir();
  if (fs::is_directory(dir)) return dir;
  const char* env = std::getenv("FORCECAP_MOCAP_DIR");
  const std::string how = env != nullptr && *env != '\0'
                              ? "FORCECAP_MOCAP_DIR=" + std::string(env) + " is not a folder"
                              : "no folder " + dir.string() + " (the default; set FORCECAP_MOCAP_DIR)";
  throw std::runtime_error("motion-capture clips not found: " + how +
                           "; it should hold bandai2/ (the Bandai Namco Research Motion Dataset 2, "
                           "CC BY-NC 4.0; docs/mocap.md says where to get it)");
}

std::filesystem::path resolve_clip_path(const std::filesystem::path& base, const std::string& word) {
  static const std::string kPrefix = "mocap:";
  if (word.compare(0, kPrefix.size(), kPrefix) == 0) return require_mocap_dir() / word.substr(kPrefix.size());
  const std::filesystem::path p(word);
  return p.is_absolute() ? p : base / p;
}

}  // namespace forcecap
