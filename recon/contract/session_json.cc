// session.json: the metadata of a session directory, read and written with every field checked.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <utility>

#include <nlohmann/json.hpp>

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

}  // namespace

// ---------------------------------------------------------------------------------------------
// public parser and formatter

std::string format_session_json(const SessionMeta& meta) {
  // refuse what the reader would refuse
  if (meta.format_version != kSessionFormatVersion) {
    throw SessionError(kMetaFile, 0, "format_version " + std::to_string(meta.format_version) +
                                         " cannot be written (this writer knows " +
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
  Json calibration;
  if (json_depth(meta.calibration_json) > kMaxJsonDepth) {
    throw SessionError(kMetaFile, 0, "calibration_json nests deeper than 64 levels");
  }
  try {
    calibration = Json::parse(meta.calibration_json);
  } catch (const Json::exception& e) {
    throw SessionError(kMetaFile, 0, std::string("calibration_json is not valid JSON: ") + e.what());
  }

  // fields in a fixed, readable order
  Json j;
  j["format_version"] = meta.format_version;
  j["source"] = meta.source;
  j["subject"] = {{"height", number_json(meta.subject.height)},
                  {"mass", number_json(meta.subject.mass)},
                  {"sex", meta.subject.sex == Sex::kFemale ? "female" : "male"}};
  Json boards = Json::array();
  for (const BoardPose& b : meta.boards) {
    boards.push_back({{"x", number_json(b.x)}, {"y", number_json(b.y)},
                      {"yaw", number_json(b.yaw)}});
  }
  j["rig"] = {{"boards", boards},
              {"camera", {{"position", vector_json(meta.camera.position)},
                          {"look_at", vector_json(meta.camera.look_at)}}}};
  j["devices"] = meta.devices;
  j["rates_hz"] = {{"boards", number_json(meta.board_rate_hz)},
                   {"hands", number_json(meta.hand_rate_hz)},
                   {"imu", number_json(meta.imu_rate_hz)},
                   {"skeleton", number_json(meta.skeleton_rate_hz)}};
  j["scenario"] = meta.scenario;
  j["seed"] = meta.seed;
  j["qpos_names"] = meta.qpos_names;
  j["physics"] = {{"newton_residual_pct_bw", number_json(meta.physics.newton_residual_pct_bw)},
                  {"euler_residual_pct", number_json(meta.physics.euler_residual_pct)},
                  {"fell", meta.physics.fell},
                  {"foot_slid", meta.physics.foot_slid},
                  {"failure", meta.physics.failure}};
  j["calibration"] = std::move(calibration);
  // invalid UTF-8 in a string is replaced rather than thrown on
  return j.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
}

SessionMeta parse_session_json(const std::string& text, const std::string& file) {
  if (json_depth(text) > kMaxJsonDepth) {
    throw SessionError(file, 0, "JSON nests deeper than 64 levels");
  }
  Json j;
  try {
    j = Json::parse(text);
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
  const JsonFields f(file);
  if (!j.is_object()) f.fail("top level is not a JSON object");

  SessionMeta m;
  const Json& version = f.at(j, "format_version", "");
  if (!version.is_number_integer() || version.get<std::int64_t>() != kSessionFormatVersion) {
    f.fail("unsupported format_version " + version.dump() + " (this reader knows " +
           std::to_string(kSessionFormatVersion) + ")");
  }
  m.source = f.string(j, "source", "");
  if (!is_known(m.source, kSources, std::size(kSources))) {
    f.fail("unknown source " + quote_field(m.source) + " (known: sim, live, import)");
  }

  const Json& subject = f.at(j, "subject", "");
  m.subject.height = f.number(subject, "height", "subject");
  m.subject.mass = f.number(subject, "mass", "subject");
  const std::string sex = f.string(subject, "sex", "subject");
  if (sex != "male" && sex != "female") {
    f.fail("field 'subject.sex': expected \"male\" or \"female\", found " + quote_field(sex));
  }
  m.subject.sex = sex == "female" ? Sex::kFemale : Sex::kMale;

  const Json& rig = f.at(j, "rig", "");
  const Json& boards = f.at(rig, "boards", "rig");
  if (!boards.is_array() || boards.size() != kNumBoards) {
    f.fail("field 'rig.boards': expected an array of 2 board poses");
  }
  for (std::size_t b = 0; b < kNumBoards; ++b) {
    const std::string path = "rig.boards[" + std::to_string(b) + "]";
    m.boards[b].x = f.number(boards[b], "x", path);
    m.boards[b].y = f.number(boards[b], "y", path);
    m.boards[b].yaw = f.number(boards[b], "yaw", path);
  }
  const Json& camera = f.at(rig, "camera", "rig");
  m.camera.position = f.vector3(camera, "position", "rig.camera");
  m.camera.look_at = f.vector3(camera, "look_at", "rig.camera");

  m.devices = f.strings(j, "devices", "");
  check_devices(m.devices, file);
  const Json& rates = f.at(j, "rates_hz", "");
  m.board_rate_hz = f.number(rates, "boards", "rates_hz");
  m.hand_rate_hz = f.number(rates, "hands", "rates_hz");
  m.imu_rate_hz = f.number(rates, "imu", "rates_hz");
  m.skeleton_rate_hz = f.number(rates, "skeleton", "rates_hz");
  m.scenario = f.string(j, "scenario", "");
  m.seed = f.unsigned_integer(j, "seed", "");
  m.qpos_names = f.strings(j, "qpos_names", "");
  if (const std::string problem = qpos_names_problem(m.qpos_names); !problem.empty()) {
    f.fail(problem);
  }

  const Json& physics = f.at(j, "physics", "");
  m.physics.newton_residual_pct_bw = f.number(physics, "newton_residual_pct_bw", "physics");
  m.physics.euler_residual_pct = f.number(physics, "euler_residual_pct", "physics");
  m.physics.fell = f.boolean(physics, "fell", "physics");
  m.physics.foot_slid = f.boolean(physics, "foot_slid", "physics");
  m.physics.failure = f.string(physics, "failure", "physics");
  m.calibration_json = f.at(j, "calibration", "").dump(-1, ' ', false,
                                                        Json::error_handler_t::replace);
  return m;
}

}  // namespace forcecap
