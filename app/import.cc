// forcecap import: balance-board recordings (CSV of corner loads, evemu-record text of the kernel
// device) into a v2 session directory (docs/recording.md).
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "app/cli.h"
#include "app/commands.h"
#include "hw/board_units.h"
#include "hw/evemu_board.h"
#include "hw/import_csv.h"
#include "hw/import_session.h"
#include "recon/contract/session.h"

namespace forcecap::app {

namespace {

namespace fs = std::filesystem;

void print_import_usage() {
  std::printf(
      "usage: forcecap import FILE -o DIR [options]\n"
      "       forcecap import --left FILE --right FILE -o DIR [options]\n\n"
      "Reads balance-board recordings and writes a session directory (format 2) that forcecap\n"
      "reconstruct runs on. One file is one board under both feet (or, for a CSV with a board\n"
      "column, every board it names); --left and --right are two boards, one foot each. The\n"
      "calibration period is found in the loads (step-on, then the first still second) unless\n"
      "--calibration gives it; the subject's mass is the board's unless --mass gives it.\n\n"
      "options:\n"
      "  -o, --out DIR          the session directory to write (refused when it is not empty)\n"
      "  --left FILE            the left board's recording; --right FILE the right board's\n"
      "  --format csv|evemu     the files' format (default: evemu when the text is evemu-record's)\n"
      "  --board left|right     the side a one-board file is stored as (default left)\n"
      "  --units kg|N           CSV load unit (default: stated by the header, e.g. tr_kg)\n"
      "  --time-unit s|ms       CSV time unit (default: stated by the header, else s, refused\n"
      "                         when a board's median step is then over 0.5 s: ms)\n"
      "  --corners A,B,C,D      the corners of the CSV's four load columns in file order, any\n"
      "                         permutation of TR,BR,TL,BL (default: from the column names)\n"
      "  --calibration S:E      the calibration period, s after the first sample\n"
      "  --stance S             arms_down (default) or tpose: the subject's pose while calibrating\n"
      "  --mass KG --height M --sex male|female   the subject (height default 1.75 m, sex male)\n"
      "  --notes TEXT           free notes kept in session.json\n"
      "  --right-start S        with --left/--right: the right recording started S s after the\n"
      "                         left one (evemu-record counts time from each file's first event,\n"
      "                         so two files are aligned by their first events; default 0)\n"
      "  --force                replace a non-empty DIR\n"
      "  -h, --help             this text\n");
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SessionError(path.string(), 0, "cannot open");
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

bool looks_like_evemu(const std::string& text) {
  return text.rfind("# EVEMU", 0) == 0 || text.rfind("N:", 0) == 0;
}

struct Args {
  std::string single, left, right, out, format, board = "left", units, time_unit, corners,
      calibration, stance = kStanceArmsDown, sex, notes, right_start;
  double mass = 0, height = 0, right_start_s = 0;
  bool force = false;
};

// One file's samples as board `board`; a CSV with a board column keeps its own boards.
std::vector<BoardSample> read_board_file(const fs::path& path, int board, const Args& a,
                                         std::vector<SessionWarning>* warnings, bool* is_evemu) {
  const std::string text = read_text(path);
  const bool evemu = a.format.empty() ? looks_like_evemu(text) : a.format == "evemu";
  *is_evemu = evemu;
  if (evemu) {
    EvemuImport e = parse_evemu_board(text, path.string(), board);
    warnings->insert(warnings->end(), e.warnings.begin(), e.warnings.end());
    std::printf("%s: evemu, %d frames, %d dropped, %zu samples\n", path.c_str(), e.frames,
                e.dropped_frames, e.samples.size());
    return std::move(e.samples);
  }
  CsvImportOptions o;
  o.board = board;
  if (!a.units.empty()) o.units = a.units == "kg" ? LoadUnit::kKilograms : LoadUnit::kNewtons;
  if (!a.time_unit.empty()) {
    o.time_unit = a.time_unit == "ms" ? TimeUnit::kMilliseconds : TimeUnit::kSeconds;
  }
  if (!a.corners.empty()) o.corners = parse_corner_order(a.corners);
  CsvImport c = parse_board_csv(text, path.string(), o);
  warnings->insert(warnings->end(), c.warnings.begin(), c.warnings.end());
  std::printf("%s: csv, %zu samples\n", path.c_str(), c.samples.size());
  return std::move(c.samples);
}

// Two boards of which an evemu-record file is one: evemu-record counts time from each file's first
// event, so the files' first events are taken as simultaneous (shifted by --right-start).
std::string alignment_warning(const Args& a) {
  char shift[96] = "";
  if (a.right_start_s != 0) std::snprintf(shift, sizeof shift, ", the right one shifted by --right-start %g s", a.right_start_s);
  return "two recordings (" + a.left + ", " + a.right +
         ") each count time from their own first event (evemu-record's clock): they are aligned by "
         "their first events" + shift +
         "; start both recordings together, or give the right one's start after the left one's "
         "with --right-start S";
}

std::string check_args(const Args& a) {
  if (a.out.empty()) return "missing -o DIR";
  if (a.single.empty() && a.left.empty() && a.right.empty()) return "missing FILE (or --left / --right)";
  if (!a.single.empty() && (!a.left.empty() || !a.right.empty())) return "FILE or --left/--right, not both";
  if (!a.format.empty() && a.format != "csv" && a.format != "evemu") return "--format must be csv or evemu";
  if (a.board != "left" && a.board != "right") return "--board must be left or right";
  if (!a.units.empty() && a.units != "kg" && a.units != "N") return "--units must be kg or N";
  if (!a.time_unit.empty() && a.time_unit != "s" && a.time_unit != "ms") return "--time-unit must be s or ms";
  if (a.stance != kStanceArmsDown && a.stance != kStanceTpose) return "--stance must be arms_down or tpose";
  if (!a.sex.empty() && a.sex != "male" && a.sex != "female") return "--sex must be male or female";
  if (!a.right_start.empty() && (a.left.empty() || a.right.empty())) return "--right-start needs --left and --right";
  return "";
}

// --right-start S into a.right_start_s (0 when not given), within a day
std::string parse_right_start(Args* a) {
  if (a->right_start.empty()) return "";
  if (std::string why = parse_number("--right-start", a->right_start, &a->right_start_s); !why.empty()) return why;
  if (!(std::abs(a->right_start_s) <= kMaxImportSpanS)) return "--right-start must be within 24 h";
  return "";
}

// START:END in seconds, END after START
std::string parse_period(const std::string& text, std::pair<double, double>* out) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) return "--calibration: expected START:END, found '" + text + "'";
  double a = 0, b = 0;
  if (std::string why = parse_number("--calibration", text.substr(0, colon), &a); !why.empty()) return why;
  if (std::string why = parse_number("--calibration", text.substr(colon + 1), &b); !why.empty()) return why;
  if (!(b > a) || a < 0) return "--calibration: need 0 <= START < END, found '" + text + "'";
  *out = {a, b};
  return "";
}

// DIR as given, without a trailing separator ("out/lean/" is the directory out/lean, not a
// place inside it), so that its siblings below are beside it.
fs::path session_dir(const std::string& out) {
  fs::path dir = fs::path(out).lexically_normal();
  if (dir.filename().empty()) dir = dir.parent_path();
  if (dir.empty() || dir.filename() == "." || dir.filename() == "..") {
    dir = fs::absolute(dir.empty() ? fs::path(".") : dir).lexically_normal();
    if (dir.filename().empty()) dir = dir.parent_path();
  }
  return dir;
}

// A new, empty directory beside `dir` named .NAME.TAG-XXXXXX (mkdtemp: unique, created by this
// process, so removing it never removes anything of the user's).
fs::path make_sibling(const fs::path& dir, const std::string& tag) {
  const fs::path parent = dir.has_parent_path() ? dir.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  std::string leaf = ".";
  leaf.append(dir.filename().string()).append(".").append(tag).append("-XXXXXX");
  std::string name = (parent / leaf).string();
  if (::mkdtemp(name.data()) == nullptr) {
    throw SessionError(parent.string(), 0, "cannot create a temporary directory: " +
                                               std::string(std::strerror(errno)));
  }
  return name;
}

// Writes the session into a fresh temporary directory beside DIR, then renames it to DIR, so a
// failed import leaves DIR as it was. With force an existing session is first renamed aside (to
// another fresh sibling) and removed only once the new one is in place; if the rename in fails it
// is put back.
void write_atomically(const fs::path& dir, const Session& session, bool force) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir, ec);
  const bool exists = fs::exists(st);
  // a link would be replaced by the new directory, not written through: refused
  if (fs::is_symlink(st)) throw SessionError(dir.string(), 0, "is a symbolic link: give the directory itself");
  if (exists && !fs::is_directory(st)) throw SessionError(dir.string(), 0, "exists and is not a directory");
  const bool empty = exists && fs::is_empty(dir, ec);
  if (exists && !empty && !force) {
    throw SessionError(dir.string(), 0, "exists and is not empty (pass --force to replace it)");
  }
  const fs::path tmp = make_sibling(dir, "import");
  try {
    write_session(tmp, session);
  } catch (...) {
    fs::remove_all(tmp, ec);  // ours: made by make_sibling
    throw;
  }
  fs::path old;
  if (exists && !empty) {
    old = make_sibling(dir, "old");
    fs::rename(dir, old, ec);  // onto the empty directory just made: POSIX rename replaces it
    if (ec) {
      const std::string why = ec.message();
      fs::remove(old, ec);
      fs::remove_all(tmp, ec);
      throw SessionError(dir.string(), 0, "cannot move the old session aside: " + why);
    }
  } else if (empty) {
    fs::remove(dir, ec);  // an empty directory only (remove refuses any other)
  }
  fs::rename(tmp, dir, ec);
  if (ec) {
    const std::string why = ec.message();
    if (!old.empty()) fs::rename(old, dir, ec);  // the old session back
    if (empty) fs::create_directory(dir, ec);   // the empty directory back
    fs::remove_all(tmp, ec);
    throw SessionError(dir.string(), 0, "cannot rename the new session into place: " + why);
  }
  if (!old.empty()) fs::remove_all(old, ec);
}

void print_summary(const Args& a, const ImportSummary& s, const SessionMeta& m) {
  for (int b = 0; b < kNumBoards; ++b) {
    if (!m.board_present[b]) continue;
    std::printf("%s board: %zu samples, %.1f Hz\n", b == 0 ? "left" : "right", s.samples[b], s.rate_hz[b]);
  }
  std::printf("duration %.2f s\n", s.duration_s);
  if (s.window_found) {
    std::printf("calibration %.2f .. %.2f s (found: %s %.2f s, total %.1f N, SD %.2f N)\n",
                s.window.start_s, s.window.end_s, s.window.step_on_seen ? "step-on at" : "loaded from",
                s.window.step_on_s, s.window.mean_n, s.window.sd_n);
  } else {
    std::printf("calibration %.2f .. %.2f s (given; total %.1f N, SD %.2f N)\n", s.window.start_s,
                s.window.end_s, s.window.mean_n, s.window.sd_n);
  }
  std::printf("mass %.1f kg (board %.1f kg), stance %s\n", s.subject_mass_kg, s.board_mass_kg,
              m.stance.c_str());
  for (const std::string& w : m.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("-> %s\n", a.out.c_str());
}

int run_import(const std::vector<std::string>& args) {
  Args a;
  std::string mass_text, height_text;
  std::vector<std::string> positional;
  if (const auto code = parse_cli(
          "import", args,
          {{{"-o", "--out"}, "a directory", store_to(&a.out)},
           {{"--left"}, "a file", store_to(&a.left)},
           {{"--right"}, "a file", store_to(&a.right)},
           {{"--format"}, "csv or evemu", store_to(&a.format)},
           {{"--board"}, "left or right", store_to(&a.board)},
           {{"--units"}, "kg or N", store_to(&a.units)},
           {{"--time-unit"}, "s or ms", store_to(&a.time_unit)},
           {{"--corners"}, "a corner order", store_to(&a.corners)},
           {{"--calibration"}, "START:END", store_to(&a.calibration)},
           {{"--stance"}, "arms_down or tpose", store_to(&a.stance)},
           {{"--mass"}, "kilograms", store_to(&mass_text)},
           {{"--height"}, "metres", store_to(&height_text)},
           {{"--sex"}, "male or female", store_to(&a.sex)},
           {{"--notes"}, "text", store_to(&a.notes)},
           {{"--right-start"}, "seconds", store_to(&a.right_start)},
           {{"--force"}, "", set_flag(&a.force)}},
          print_import_usage, &positional)) {
    return *code;
  }
  if (positional.size() > 1) return usage_error("import", "one FILE, or --left and --right");
  if (!positional.empty()) a.single = positional[0];
  if (const std::string why = check_args(a); !why.empty()) return usage_error("import", why);

  ImportSettings settings;
  if (!mass_text.empty()) {
    if (std::string why = parse_number("--mass", mass_text, &a.mass); !why.empty()) return usage_error("import", why);
    if (!(a.mass > 0)) return usage_error("import", "--mass must be positive");
    settings.mass_kg = a.mass;
  }
  if (!height_text.empty()) {
    if (std::string why = parse_number("--height", height_text, &a.height); !why.empty()) return usage_error("import", why);
    if (!(a.height >= 1.2 && a.height <= 2.2)) return usage_error("import", "--height must be 1.2..2.2 m");
    settings.height_m = a.height;
  }
  if (std::string why = parse_right_start(&a); !why.empty()) return usage_error("import", why);
  if (!a.sex.empty()) settings.sex = a.sex == "female" ? Sex::kFemale : Sex::kMale;
  if (!a.calibration.empty()) {
    std::pair<double, double> period;
    if (std::string why = parse_period(a.calibration, &period); !why.empty()) return usage_error("import", why);
    settings.calibration = period;
  }
  if (!a.corners.empty()) {
    try {
      parse_corner_order(a.corners);
    } catch (const std::invalid_argument& e) {
      return usage_error("import", e.what());
    }
  }
  settings.stance = a.stance;
  settings.notes = a.notes;

  try {
    std::vector<SessionWarning> warnings;
    std::vector<BoardSample> samples;
    if (!a.single.empty()) {
      const int board = a.board == "right" ? 1 : 0;
      bool evemu = false;
      samples = read_board_file(a.single, board, a, &warnings, &evemu);
      settings.present = {false, false};
      for (const BoardSample& s : samples) settings.present[s.board] = true;
      const bool one = !(settings.present[0] && settings.present[1]);
      for (int b = 0; b < kNumBoards; ++b)
        settings.poses[b] = one ? single_board_pose() : two_board_pose(b);
    } else {
      std::array<bool, kNumBoards> evemu{};
      for (int b = 0; b < kNumBoards; ++b) {
        const std::string& file = b == 0 ? a.left : a.right;
        settings.present[b] = !file.empty();
        if (file.empty()) continue;
        std::vector<BoardSample> one = read_board_file(file, b, a, &warnings, &evemu[b]);
        for (BoardSample& s : one) {
          s.board = b;  // the side the option names
          if (b == 1) s.t += a.right_start_s;
        }
        samples.insert(samples.end(), one.begin(), one.end());
      }
      const bool two = settings.present[0] && settings.present[1];
      if (two && (evemu[0] || evemu[1])) settings.warnings.push_back(alignment_warning(a));
      for (int b = 0; b < kNumBoards; ++b)
        settings.poses[b] = two ? two_board_pose(b) : single_board_pose();
    }
    for (const SessionWarning& w : warnings)
      std::fprintf(stderr, "%s:%d: warning: %s\n", w.file.c_str(), w.line, w.reason.c_str());
    if (!warnings.empty()) {
      if (!settings.notes.empty()) settings.notes += '\n';
      settings.notes.append(std::to_string(warnings.size()));
      settings.notes.append(" import warnings on the input files (rows or frames dropped, columns ignored; "
                            "printed by forcecap import)");
    }
    ImportSummary summary;
    Session session;
    try {
      session = assemble_import(std::move(samples), settings, &summary);
    } catch (const std::runtime_error& e) {
      if (dynamic_cast<const SessionError*>(&e)) throw;
      // the reason is about the recording: name the files it came from
      const std::string files = a.single.empty() ? a.left + (a.left.empty() || a.right.empty() ? "" : " + ") + a.right
                                                 : a.single;
      std::fprintf(stderr, "forcecap import: %s: %s\n", files.c_str(), e.what());
      return 1;
    }
    write_atomically(session_dir(a.out), session, a.force);
    print_summary(a, summary, session.meta);
    return 0;
  } catch (const SessionError& e) {
    std::fprintf(stderr, "forcecap import: %s:%d: %s\n", e.file().c_str(), e.line(), e.reason().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "forcecap import: %s\n", e.what());
  }
  return 1;
}

}  // namespace

static const bool registered_import = register_command(
    {"import", "balance-board recordings (CSV, evemu-record) into a session directory", &run_import});

}  // namespace forcecap::app
