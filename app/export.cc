// forcecap export: the reconstructed motion of a session as BVH, a motion CSV, OpenSim .mot/.trc
// and C3D (docs/export.md).
#include <cstdio>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "recon/contract/session.h"
#include "recon/export/bvh_export.h"
#include "recon/export/c3d_export.h"
#include "recon/export/export_data.h"
#include "recon/export/tables.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_export_usage() {
  std::printf(
      "usage: forcecap export SESSION_DIR [--bvh FILE] [--csv FILE] [--mot FILE] [--trc FILE]\n"
      "                       [--c3d FILE]\n\n"
      "Writes the session's reconstructed motion (poses.csv: run forcecap reconstruct first) in\n"
      "the formats asked for (at least one). Layouts, axes and units: docs/export.md.\n\n"
      "options:\n"
      "  --bvh FILE   the motion on the humanoid's skeleton, metres, Y up (Blender: File > Import >\n"
      "               Motion Capture (.bvh), scale 1)\n"
      "  --csv FILE   COM, linear and angular momenta, each foot's vertical force and COP per pose\n"
      "               (needs the boards)\n"
      "  --mot FILE   OpenSim ground reaction forces per foot (ExternalLoads), Y up (needs the boards)\n"
      "  --trc FILE   OpenSim virtual markers, mm, Y up\n"
      "  --c3d FILE   markers, COM and the boards as type-2 force plates, mm, Z up (without plates\n"
      "               when the boards are absent or give no calibration)\n"
      "  -h, --help   this text\n");
}

struct Output {
  const char* option;
  std::string path;
};

// the directory an output goes into must exist: a typo must not scatter files
std::string check_output(const Output& o) {
  const fs::path p(o.path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir)) return std::string(o.option) + ": no such directory: " + dir.string();
  if (fs::is_directory(p)) return std::string(o.option) + ": is a directory: " + o.path;
  return "";
}

std::string format_output(const std::string& option, const ExportData& data, const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  if (option == "--bvh") return format_bvh(data);
  if (option == "--csv") return format_motion_csv(data);
  if (option == "--mot") return format_mot(data, name);
  if (option == "--trc") return format_trc(data, name);
  return write_c3d(make_c3d(data), path);
}

int run_export(const std::vector<std::string>& args) {
  std::vector<Output> outputs = {{"--bvh", ""}, {"--csv", ""}, {"--mot", ""}, {"--trc", ""}, {"--c3d", ""}};
  std::vector<CliOption> options;
  for (Output& o : outputs) options.push_back({{o.option}, "a file", store_to(&o.path)});
  std::vector<std::string> positional;
  if (const auto code = parse_cli("export", args, options, print_export_usage, &positional)) return *code;
  if (positional.size() > 1) return usage_error("export", "one session at a time");
  if (positional.empty()) return usage_error("export", "missing SESSION_DIR");
  const std::string session_dir = positional[0];
  if (!fs::is_directory(session_dir)) return usage_error("export", "not a directory: " + session_dir);
  std::vector<Output> wanted;
  for (const Output& o : outputs) {
    if (o.path.empty()) continue;
    if (const std::string why = check_output(o); !why.empty()) return usage_error("export", why);
    // two formats into one file would leave only the last one written
    for (const Output& w : wanted) {
      if (fs::weakly_canonical(w.path) == fs::weakly_canonical(o.path))
        return usage_error("export", std::string(w.option) + " and " + o.option + " name the same file: " + o.path);
    }
    wanted.push_back(o);
  }
  if (wanted.empty()) return usage_error("export", "nothing to write: give --bvh, --csv, --mot, --trc or --c3d");
  try {
    const Session session = read_session(session_dir);
    for (const SessionWarning& w : session.warnings)
      std::fprintf(stderr, "%s:%d: warning: %s\n", w.file.c_str(), w.line, w.reason.c_str());
    const ExportData data = gather_export(session, session_dir);
    // every file formatted before any is written, and all written beside their places before
    // any is renamed in: a failing format or write changes nothing
    std::vector<std::pair<fs::path, std::string>> files;
    for (const Output& o : wanted) files.emplace_back(o.path, format_output(o.option, data, o.path));
    replace_files(files);
    for (std::size_t i = 0; i < wanted.size(); ++i) {
      std::printf("%s: %zu frames at %.6g Hz -> %s\n", session_dir.c_str(), data.frames.size(),
                  1.0 / data.frame_time, wanted[i].path.c_str());
      if (std::string(wanted[i].option) == "--c3d" && !data.boards_missing.empty()) {
        std::fprintf(stderr, "forcecap export: %s: markers and COM only, no force plates: %s/boards.csv: %s\n",
                     wanted[i].path.c_str(), session_dir.c_str(), data.boards_missing.c_str());
      }
    }
    return 0;
  } catch (const FileError& e) {
    std::fprintf(stderr, "forcecap export: %s\n", e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap export: %s\n", e.what());
  }
  return 1;
}

}  // namespace

static const bool registered_export = register_command(
    {"export", "write a reconstructed session as BVH, CSV, OpenSim .mot/.trc or C3D", &run_export});

}  // namespace forcecap::app
