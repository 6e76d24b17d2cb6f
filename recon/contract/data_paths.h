// Where forcecap finds its data (models/, scenarios/): $FORCECAP_DATA_DIR, else the source tree it
// was built from, else the install prefix. Motion-capture clips live outside it: mocap_dir().
#pragma once

#include <filesystem>
#include <string>

namespace forcecap {

// The directory holding models/ and scenarios/. Throws std::runtime_error when none is found.
std::filesystem::path data_dir();

// data_dir() / "models" / relative.
std::filesystem::path model_path(const std::filesystem::path& relative);

// The folder of motion-capture clips (data, not shipped with forcecap; docs/mocap.md says where to
// get them): $FORCECAP_MOCAP_DIR, else ../shared/mocap beside the data directory. The folder may
// not exist; require_mocap_dir() checks.
std::filesystem::path mocap_dir();

// mocap_dir(), or std::runtime_error saying where it looked, which setting moves it and where the
// clips come from.
std::filesystem::path require_mocap_dir();

// A clip path as written in a scenario: "mocap:REL" is REL under require_mocap_dir(); anything
// else is relative to `base` (the scenario's folder) unless absolute.
std::filesystem::path resolve_clip_path(const std::filesystem::path& base, const std::string& word);

}  // namespace forcecap
