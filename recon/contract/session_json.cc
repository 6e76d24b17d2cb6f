// session.json: the metadata of a session directory, read and written with every field checked.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <utility>

#include <nlohmann/json.hpp>

#include "recon/body/humanoid.h"
#include "recon/contract/session_csv.h"

namespace forcecap {

using namespace session_detail;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kSources[] = {"sim", "live", "import"};
constexpr int kMaxJsonDepth = 64;

// ---------------------------------------------------------------------------------------------
// session.json

// Non-finite numbers are not JSON: they are written as the strings "nan", "inf" and "-inf".
Json number_json(double v) {
  if (std::isfinite(v)) return v;
  return format_double(std::isnan(v) ? std::numeric_limits<double>::quiet_NaN() : v);
}

Json vector_json(const Eigen::Vector3d& v) {
  return Json::array({number_json(v.x()), number_json(v.y()), number_json(v.z())});
}

bool is_known(const std::string& name, const char* const* names, std::size_t count) {
  return std::find(names, names + count, name) != names + count;
}

// The reason a list of qpos names is unusable as CSV columns, or an empty string.
std::string qpos_names_problem(const std::vector<std::string>& names) {
  std::set<std::string> seen;
  for (const std::string& name : names) {
    if (name.empty()) return "qpos_names has an empty name";
    for (char c : name) {
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                      c == '_';
      if (!ok) return "qpos_names: " + quote_field(name) + " is not [A-Za-z0-9_]+";
    }
    if (name == "t") return "qpos_names: 't' is the timestamp column";
    if (!seen.insert(name).second) return "qpos_names: " + quote_field(name) + " appears twice";
  }
  return "";
}

// Reads typed fields of session.json; errors name the dotted path of the field.
class JsonFields {
 public:
  explicit JsonFields(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& reason) const { throw SessionError(file_, 0, reason); }

  const Json& at(const Json& obj, const char* key, const std::string& path) const {
    if (!obj.is_object()) fail("'" + path + "' is not an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail("missing field '" + join(path, key) + "'");
    return *it;
  }

  double number(const Json& obj, const char* key, const std::string& path) const {
    const Json& v = at(obj, key, path);
    if (v.is_number()) return v.get<double>();
    if (v.is_string()) {
      const std::string& s = v.get_ref<const std::string&>();
      if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
      if (s == "inf") return std::numeric_limits<double>::infinity();
      if (s == "-inf") return -std::numeric_limits<double>::infinity();
    }
    fail("field '" + join(path, key) + "': expected a number");
  }

  bool has(const Json& obj, const char* key) const {
    return obj.is_object() && obj.find(key) != obj.end();
  }

  // A number that must be finite (a board pose, a calibration time).
  double finite(const Json& obj, const char* key, const std::string& path) const {
    const double v = number(obj, key, path);
    if (!std::isfinite(v)) fail("field '" + join(path, key) + "': not finite (" + format_double(v) + ")");
    return v;
  }

  std::string string(const Json& obj, const char* key, const std::string& path) const {
    const Json& v = at(obj, key, path);
    if (!v.is_string()) fail("field '" + join(path, key) + "': expected a string");
    return v.get<std::string>();
  }

  bool boolean(const Json& obj, const char* key, const std::string& path) const {
    const Json& v = at(obj, key, path);
    if (!v.is_boolean()) fail("field '" + join(path, key) + "': expected true or false");
    return v.get<bool>();
  }

  std::uint64_t unsigned_integer(const Json& obj, const char* key, const std::string& path) const {
    const Json& v = at(obj, key, path);
    if (!v.is_number_unsigned()) {
      fail("field '" + join(path, key) + "': expected a non-negative integer");
    }
    return v.get<std::uint64_t>();
  }

  Eigen::Vector3d vector3(const Json& obj, const char* key, const std::string& path) const {
    const Json& v = at(obj, key, path);
    if (!v.is_array() || v.size() != 3) {
      fail("field '" + join(path, key) + "': expected an array of 3 numbers");
    }
    Json wrapped = Json::object({{"0", v[0]}, {"1", v[1]}, {"2", v[2]}});
    const std::string p = join(path, key);
    return {number(wrapped, "0", p), number(wrapped, "1", p), number(wrapped, "2", p)};
  }

  std::vector<std::string> strings(const Json& obj, const char* key,
                                   const std::string& path) const {
    const Json& v = at(obj, key, path);
    if (!v.is_array()) fail("field '" + join(path, key) + "': expected an array of strings");
    std::vector<std::string> out;
    for (const Json& e : v) {
      if (!e.is_string()) fail("field '" + join(path, key) + "': expected an array of strings");
      out.push_back(e.get<std::string>());
    }
    return out;
  }

 private:
  static std::string join(const std::string& path, const char* key) {
    return path.empty() ? std::string(key) : path + "." + key;
  }
  std::string file_;
};

// Nesting depth of JSON text outside strings, to refuse input that would recurse too deeply.
int json_depth(const std::string& text) {
  int depth = 0, max_depth = 0;
  bool in_string = false, escaped = false;
  for (char c : text) {
    if (in_string) {
      if (escaped) {
        escaped = false;
      } else if (c == '\\') {
        escaped = true;
      } else if (c == '"') {
        in_string = false;
      }
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      max_depth = std::max(max_depth, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return max_depth;
}

void check_devices(const std::vector<std::string>& devices, const std::string& file) {
  std::set<std::string> seen;
  for (const std::string& d : devices) {
    if (!is_known(d, kDeviceNames, std::size(kDeviceNames))) {
      throw SessionError(file, 0, "unknown device " + quote_field(d) +
                                      " (known: boards, hands, imu, skeleton)");
    }
    if (!seen.insert(d).second) {
      throw SessionError(file, 0, "device " + quote_field(d) + " listed twice");
    }
  }
}

constexpr const char* kSideNames[kNumBoards] = {"left", "right"};

// What the writer and the reader both refuse in the v2 fields.
std::string meta_problem(const SessionMeta& m) {
  for (int b = 0; b < kNumBoards; ++b) {
    if (!m.board_present[b]) continue;
    const BoardPose& p = m.boards[b];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.yaw)) {
      return std::string("rig.boards: the ") + kSideNames[b] + " board's pose is not finite";
    }
  }
  if (!m.board_present[0] && !m.board_present[1]) return "rig.boards: no board";
  if (m.stance != kStanceTpose && m.stance != kStanceArmsDown) {
    return "calibration_period.stance: expected \"tpose\" or \"arms_down\", found " +
           quote_field(m.stance);
  }
  if (m.calibration_start_s.has_value() != m.calibration_end_s.has_value()) {
    return "calibration_period: start_s and end_s go together";
  }
  if (m.calibration_start_s) {
    const double a = *m.calibration_start_s, b = *m.calibration_end_s;
    if (!std::isfinite(a) || !std::isfinite(b)) return "calibration_period: not finite";
    if (!(b > a)) return "calibration_period: end_s " + format_double(b) + " is not after start_s " + format_double(a);
  }
  return "";
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// public parser and formatter

namespace {

Json boards_json(const SessionMeta& meta) {
  Json boards = Json::array();
  for (int b = 0; b < kNumBoards; ++b) {
    if (!meta.board_present[b]) continue;
    boards.push_back({{"side", kSideNames[b]}, {"x", number_json(meta.boards[b].x)},
                      {"y", number_json(meta.boards[b].y)},
                      {"yaw", number_json(meta.boards[b].yaw)}});
  }
  return boards;
}

Json rates_json(const SessionMeta& meta) {
  const double rates[] = {meta.board_rate_hz, meta.hand_rate_hz, meta.imu_rate_hz,
                          meta.skeleton_rate_hz};
  Json j = Json::object();
  for (std::size_t d = 0; d < std::size(kDeviceNames); ++d) {
    const bool listed = std::find(meta.devices.begin(), meta.devices.end(), kDeviceNames[d]) !=
                        meta.devices.end();
    // a rig session states every rate; a recording only those of its devices
    if (meta.has_rig_fields || listed) j[kDeviceNames[d]] = number_json(rates[d]);
  }
  return j;
}

}  // namespace

std::string format_session_json(const SessionMeta& meta) {
  // refuse what the reader would refuse
  if (meta.format_version < kOldestSessionFormatVersion ||
      meta.format_version > kSessionFormatVersion) {
    throw SessionError(kMetaFile, 0, "format_version " + std::to_string(meta.format_version) +
                                         " cannot be written (this writer knows " +
                                         std::to_string(kOldestSessionFormatVersion) + ".." +
                                         std::to_string(kSessionFormatVersion) + ")");
  }
  if (!is_known(meta.source, kSources, std::size(kSources))) {
    throw SessionError(kMetaFile, 0, "unknown source " + quote_field(meta.source) +
                                         " (known: sim, live, import)");
  }
  check_devices(meta.devices, kMetaFile);
  if (const std::string problem = qpos_names_problem(meta.qpos_names); !problem.empty()) {
    throw SessionError(kMetaFile, 0, problem);
  }
  if (const std::string problem = meta_problem(meta); !problem.empty()) {
    throw SessionError(kMetaFile, 0, problem);
  }
  Json calibration;
  if (json_depth(meta.calibration_json) > kMaxJsonDepth) {
    throw SessionError(kMetaFile, 0, "calibration_json nests deeper than 64 levels");
  }
  try {
    calibration = Json::parse(meta.calibration_json);
  } catch (const Json::exception& e) {
    throw SessionError(kMetaFile, 0, std::string("calibration_json is not valid JSON: ") + e.what());
  }

  // fields in a fixed, readable order; always version 2
  Json j;
  j["format_version"] = kSessionFormatVersion;
  j["source"] = meta.source;
  Json subject = {{"height", number_json(meta.subject.height)}};
  if (meta.subject_mass_given) subject["mass"] = number_json(meta.subject.mass);
  subject["sex"] = meta.subject.sex == Sex::kFemale ? "female" : "male";
  j["subject"] = std::move(subject);
  j["rig"] = {{"boards", boards_json(meta)}};
  if (meta.has_rig_fields) {
    j["rig"]["camera"] = {{"position", vector_json(meta.camera.position)},
                          {"look_at", vector_json(meta.camera.look_at)}};
  }
  j["devices"] = meta.devices;
  j["rates_hz"] = rates_json(meta);
  Json period = Json::object();
  if (meta.calibration_start_s) {
    period["start_s"] = *meta.calibration_start_s;
    period["end_s"] = *meta.calibration_end_s;
  }
  period["stance"] = meta.stance;
  j["calibration_period"] = std::move(period);
  j["notes"] = meta.notes;
  j["warnings"] = meta.warnings;
  if (meta.has_rig_fields) {
    j["scenario"] = meta.scenario;
    j["seed"] = meta.seed;
  }
  j["qpos_names"] = meta.qpos_names;
  if (meta.has_rig_fields) {
    j["physics"] = {{"newton_residual_pct_bw", number_json(meta.physics.newton_residual_pct_bw)},
                    {"euler_residual_pct", number_json(meta.physics.euler_residual_pct)},
                    {"fell", meta.physics.fell},
                    {"foot_slid", meta.physics.foot_slid},
                    {"failure", meta.physics.failure}};
    if (meta.physics.timestep_s > 0) j["physics"]["timestep_s"] = number_json(meta.physics.timestep_s);
  }
  j["calibration"] = std::move(calibration);
  // invalid UTF-8 in a string is replaced rather than thrown on
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

namespace {

Json parse_json_text(const std::string& text, const std::string& file) {
  if (json_depth(text) > kMaxJsonDepth) {
    throw SessionError(file, 0, "JSON nests deeper than 64 levels");
  }
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // the parser reports a byte offset; name its line
    const std::size_t byte = std::min<std::size_t>(e.byte, text.size());
    const int line =
        1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(byte), '\n'));
    throw SessionError(file, line, std::string("invalid JSON: ") + e.what());
  } catch (const Json::exception& e) {
    // e.g. a number too large for a double
    throw SessionError(file, 0, std::string("invalid JSON: ") + e.what());
  }
}

// subject: every field required in version 1; in version 2 each is optional (docs/session_format.md:
// a missing height is the default 1.75 m, a missing sex male, a missing mass the board's weight)
void parse_subject(const JsonFields& f, const Json& j, bool v1, SessionMeta* m) {
  const Json& subject = f.at(j, "subject", "");
  if (v1 || f.has(subject, "height")) m->subject.height = f.number(subject, "height", "subject");
  m->subject_mass_given = v1 || f.has(subject, "mass");
  if (m->subject_mass_given) m->subject.mass = f.number(subject, "mass", "subject");
  if (v1 || f.has(subject, "sex")) {
    const std::string sex = f.string(subject, "sex", "subject");
    if (sex != "male" && sex != "female") {
      f.fail("field 'subject.sex': expected \"male\" or \"female\", found " + quote_field(sex));
    }
    m->subject.sex = sex == "female" ? Sex::kFemale : Sex::kMale;
  }
}

// rig.boards: version 1 has exactly two poses (left, right); version 2 one or two, each naming
// its side
void parse_boards(const JsonFields& f, const Json& rig, bool v1, SessionMeta* m) {
  const Json& boards = f.at(rig, "boards", "rig");
  if (v1) {
    if (!boards.is_array() || boards.size() != kNumBoards) {
      f.fail("field 'rig.boards': expected an array of 2 board poses");
    }
  } else if (!boards.is_array() || boards.empty() || boards.size() > kNumBoards) {
    f.fail("field 'rig.boards': expected an array of 1 or 2 board poses");
  }
  m->board_present = {v1, v1};
  for (std::size_t i = 0; i < boards.size(); ++i) {
    const std::string path = "rig.boards[" + std::to_string(i) + "]";
    std::size_t b = i;
    if (!v1) {
      const std::string side = f.string(boards[i], "side", path);
      if (side != kSideNames[0] && side != kSideNames[1]) {
        f.fail("field '" + path + ".side': expected \"left\" or \"right\", found " +
               quote_field(side));
      }
      b = side == kSideNames[0] ? 0 : 1;
      if (m->board_present[b]) f.fail("field 'rig.boards': the " + side + " board appears twice");
      m->board_present[b] = true;
    }
    m->boards[b].x = f.finite(boards[i], "x", path);
    m->boards[b].y = f.finite(boards[i], "y", path);
    m->boards[b].yaw = f.finite(boards[i], "yaw", path);
  }
}

void parse_rates(const JsonFields& f, const Json& j, bool v1, SessionMeta* m) {
  if (!v1 && !f.has(j, "rates_hz")) return;
  const Json& rates = f.at(j, "rates_hz", "");
  double* out[] = {&m->board_rate_hz, &m->hand_rate_hz, &m->imu_rate_hz, &m->skeleton_rate_hz};
  for (std::size_t d = 0; d < std::size(kDeviceNames); ++d) {
    if (v1 || f.has(rates, kDeviceNames[d])) *out[d] = f.number(rates, kDeviceNames[d], "rates_hz");
  }
}

void parse_calibration_period(const JsonFields& f, const Json& j, SessionMeta* m) {
  if (!f.has(j, "calibration_period")) return;
  const Json& period = f.at(j, "calibration_period", "");
  if (!period.is_object()) f.fail("'calibration_period' is not an object");
  if (f.has(period, "start_s") || f.has(period, "end_s")) {
    m->calibration_start_s = f.finite(period, "start_s", "calibration_period");
    m->calibration_end_s = f.finite(period, "end_s", "calibration_period");
  }
  if (f.has(period, "stance")) m->stance = f.string(period, "stance", "calibration_period");
}

void parse_simulator_fields(const JsonFields& f, const Json& j, bool v1, SessionMeta* m) {
  const Json& rig = f.at(j, "rig", "");
  m->has_rig_fields = v1 || f.has(j, "physics");
  if (v1 || f.has(rig, "camera")) {
    const Json& camera = f.at(rig, "camera", "rig");
    m->camera.position = f.vector3(camera, "position", "rig.camera");
    m->camera.look_at = f.vector3(camera, "look_at", "rig.camera");
  }
  if (v1 || f.has(j, "scenario")) m->scenario = f.string(j, "scenario", "");
  if (v1 || f.has(j, "seed")) m->seed = f.unsigned_integer(j, "seed", "");
  if (!m->has_rig_fields) return;
  const Json& physics = f.at(j, "physics", "");
  m->physics.newton_residual_pct_bw = f.number(physics, "newton_residual_pct_bw", "physics");
  m->physics.euler_residual_pct = f.number(physics, "euler_residual_pct", "physics");
  m->physics.fell = f.boolean(physics, "fell", "physics");
  m->physics.foot_slid = f.boolean(physics, "foot_slid", "physics");
  m->physics.failure = f.string(physics, "failure", "physics");
  if (f.has(physics, "timestep_s")) {
    const double h = f.finite(physics, "timestep_s", "physics");
    if (!(h > 0)) f.fail("field 'physics.timestep_s': not a step (" + format_double(h) + " s)");
    m->physics.timestep_s = h;
  }
}

}  // namespace

SessionMeta parse_session_json(const std::string& text, const std::string& file) {
  const Json j = parse_json_text(text, file);
  const JsonFields f(file);
  if (!j.is_object()) f.fail("top level is not a JSON object");

  SessionMeta m;
  const Json& version = f.at(j, "format_version", "");
  if (!version.is_number_integer() || version.get<std::int64_t>() < kOldestSessionFormatVersion) {
    f.fail("unsupported format_version " + version.dump() + " (this reader knows " +
           std::to_string(kOldestSessionFormatVersion) + ".." +
           std::to_string(kSessionFormatVersion) + ")");
  }
  if (version.get<std::int64_t>() > kSessionFormatVersion) {
    f.fail("format_version " + version.dump() + " is newer than this forcecap reads (" +
           std::to_string(kOldestSessionFormatVersion) + ".." +
           std::to_string(kSessionFormatVersion) +
           "): update forcecap, or re-import the recording with this version");
  }
  m.format_version = static_cast<int>(version.get<std::int64_t>());
  const bool v1 = m.format_version == 1;
  m.source = f.string(j, "source", "");
  if (!is_known(m.source, kSources, std::size(kSources))) {
    f.fail("unknown source " + quote_field(m.source) + " (known: sim, live, import)");
  }
  parse_subject(f, j, v1, &m);
  parse_boards(f, f.at(j, "rig", ""), v1, &m);
  m.devices = f.strings(j, "devices", "");
  check_devices(m.devices, file);
  parse_rates(f, j, v1, &m);
  if (!v1) {
    parse_calibration_period(f, j, &m);
    if (f.has(j, "notes")) m.notes = f.string(j, "notes", "");
    if (f.has(j, "warnings")) m.warnings = f.strings(j, "warnings", "");
  }
  parse_simulator_fields(f, j, v1, &m);
  // the forcecap humanoid's columns when a recording does not name them
  m.qpos_names = v1 || f.has(j, "qpos_names") ? f.strings(j, "qpos_names", "")
                                               : qpos_names(make_humanoid(Subject{}));
  if (const std::string problem = qpos_names_problem(m.qpos_names); !problem.empty()) {
    f.fail(problem);
  }
  if (const std::string problem = meta_problem(m); !problem.empty()) f.fail(problem);
  if (v1 || f.has(j, "calibration")) {
    m.calibration_json =
        f.at(j, "calibration", "").dump(-1, ' ', false, Json::error_handler_t::replace);
  }
  return m;
}

}  // namespace forcecap
