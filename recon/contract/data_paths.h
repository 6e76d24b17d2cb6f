// Where forcecap finds its data (models/, scenarios/): $FORCECAP_DATA_DIR, else the source tree it
// was built from, else the install prefix.
#pragma once

#include <filesystem>

namespace forcecap {

// The directory holding models/ and scenarios/. Throws std::runtime_error when none is found.
std::filesystem::path data_dir();

// data_dir() / "models" / relative.
std::filesystem::path model_path(const std::filesystem::path& relative);

}  // namespace forcecap
