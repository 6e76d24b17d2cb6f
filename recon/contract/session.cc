#include "recon/contract/session.h"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <sstream>
#include <utility>

#include <nlohmann/json.hpp>

#include "recon/contract/csv.h"

namespace forcecap {

namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kMetaFile = "session.json";
constexpr const char* kDeviceNames[] = {"boards", "hands", "imu", "skeleton"};
constexpr const char* kStreamFiles[] = {"boards.csv", "hands.csv", "imu.csv",
                                        "skeleton.csv", "truth.csv", "poses.csv"};
enum Stream : int { kBoards, kHands, kImu, kSkeleton, kTruth, kPoses, kNumStreams };
constexpr const char* kSources[] = {"sim", "live", "import"};
constexpr int kMaxJsonDepth = 64;

// ---------------------------------------------------------------------------------------------
// columns

void add_xyz(std::vector<std::string>& cols, const std::string& name) {
  for (const char* axis : {"_x", "_y", "_z"}) cols.push_back(name + axis);
}

std::vector<std::string> columns_of(Stream stream, const std::vector<std::string>& qpos_names) {
  std::vector<std::string> cols = {"t"};
  switch (stream) {
    case kBoards:
      cols.insert(cols.end(), {"board", "tr", "br", "tl", "bl"});
      break;
    case kHands:
      add_xyz(cols, "lhand");
      add_xyz(cols, "rhand");
      cols.insert(cols.end(), {"lhand_valid", "rhand_valid"});
      break;
    case kImu:
      cols.push_back("hand");
      add_xyz(cols, "accel");
      add_xyz(cols, "gyro");
      break;
    case kSkeleton:
      for (const char* joint : skeleton_joint_names()) {
        add_xyz(cols, joint);
        cols.push_back(std::string(joint) + "_conf");
      }
      break;
    case kTruth:
      cols.insert(cols.end(), qpos_names.begin(), qpos_names.end());
      for (const char* v : {"com", "p", "l", "lhand", "rhand", "lfoot", "rfoot", "lgrf", "rgrf"}) {
        add_xyz(cols, v);
      }
      cols.insert(cols.end(), {"lcontact", "rcontact"});
      break;
    case kPoses:
      cols.insert(cols.end(), qpos_names.begin(), qpos_names.end());
      for (const char* v : {"com", "p", "l", "lfoot", "rfoot"}) add_xyz(cols, v);
      cols.insert(cols.end(), {"lcontact", "rcontact", "flags"});
      break;
    case kNumStreams:
      break;
  }
  return cols;
}

// ---------------------------------------------------------------------------------------------
// time order: strictly increasing per key (board, hand) or per stream (one key)

class TimeOrder {
 public:
  explicit TimeOrder(int keys) : last_(static_cast<std::size_t>(keys)), line_(last_.size(), 0) {}

  // Returns an empty string when t is after the key's previous time, else the reason.
  std::string check(int key, double t, int line, const char* key_name) {
    const std::size_t k = static_cast<std::size_t>(key);
    std::string reason;
    if (line_[k] > 0 && !(t > last_[k])) {
      reason = "time " + format_double(t) + " is not after the previous time " +
               format_double(last_[k]) +
               (key_name ? std::string(" of ") + key_name + " " + std::to_string(key) : "") +
               " (line " + std::to_string(line_[k]) + ")";
    }
    last_[k] = t;
    line_[k] = line;
    return reason;
  }

 private:
  std::vector<double> last_;
  std::vector<int> line_;
};

// Checks a row about to be written with what the reader will check, so that a writer never makes a
// file the reader rejects.
class RowCheck {
 public:
  RowCheck(std::string file, int keys, const char* key_name, std::size_t qpos_width)
      : file_(std::move(file)), order_(keys), key_name_(key_name), qpos_width_(qpos_width) {}

  // Checks one row; `line` is the 1-based line it will occupy.
  void check(double t, int key, int line, std::size_t qpos_size = 0) {
    if (!std::isfinite(t)) {
      throw SessionError(file_, line, "timestamp is not finite: " + format_double(t));
    }
    const int keys = key_name_ ? 2 : 1;
    if (key < 0 || key >= keys) {
      throw SessionError(file_, line, std::string(key_name_ ? key_name_ : "key") + " index " +
                                          std::to_string(key) + " out of range 0..1");
    }
    if (qpos_size != qpos_width_) {
      throw SessionError(file_, line, "qpos has " + std::to_string(qpos_size) +
                                          " values but meta.qpos_names names " +
                                          std::to_string(qpos_width_));
    }
    const std::string reason = order_.check(key, t, line, key_name_);
    if (!reason.empty()) throw SessionError(file_, line, reason);
  }

 private:
  std::string file_;
  TimeOrder order_;
  const char* key_name_;
  std::size_t qpos_width_;
};

// ---------------------------------------------------------------------------------------------
// rows: one function per stream that appends a sample

void put_xyz(CsvWriter& w, const Eigen::Vector3d& v) {
  w.add(v.x());
  w.add(v.y());
  w.add(v.z());
}

void put_row(CsvWriter& w, const BoardSample& s) {
  w.add(s.t);
  w.add_int(s.board);
  for (double load : s.load) w.add(load);
  w.end_row();
}

void put_row(CsvWriter& w, const HandSample& s) {
  w.add(s.t);
  put_xyz(w, s.left);
  put_xyz(w, s.right);
  w.add_int(s.left_valid ? 1 : 0);
  w.add_int(s.right_valid ? 1 : 0);
  w.end_row();
}

void put_row(CsvWriter& w, const ImuSample& s) {
  w.add(s.t);
  w.add_int(s.hand);
  put_xyz(w, s.accel);
  put_xyz(w, s.gyro);
  w.end_row();
}

void put_row(CsvWriter& w, const SkeletonSample& s) {
  w.add(s.t);
  for (int j = 0; j < kNumSkeletonJoints; ++j) {
    put_xyz(w, s.pos[static_cast<std::size_t>(j)]);
    w.add(s.confidence[static_cast<std::size_t>(j)]);
  }
  w.end_row();
}

void put_row(CsvWriter& w, const TruthRecord& s) {
  w.add(s.t);
  for (Eigen::Index i = 0; i < s.qpos.size(); ++i) w.add(s.qpos[i]);
  for (const Eigen::Vector3d* v :
       {&s.com, &s.p, &s.l, &s.lhand, &s.rhand, &s.lfoot, &s.rfoot, &s.lgrf, &s.rgrf}) {
    put_xyz(w, *v);
  }
  w.add_int(s.lcontact ? 1 : 0);
  w.add_int(s.rcontact ? 1 : 0);
  w.end_row();
}

void put_row(CsvWriter& w, const PoseRecord& s) {
  w.add(s.t);
  for (Eigen::Index i = 0; i < s.qpos.size(); ++i) w.add(s.qpos[i]);
  for (const Eigen::Vector3d* v : {&s.com, &s.p, &s.l, &s.lfoot, &s.rfoot}) put_xyz(w, *v);
  w.add_int(s.lcontact ? 1 : 0);
  w.add_int(s.rcontact ? 1 : 0);
  w.add_int(s.flags);
  w.end_row();
}

// the key and qpos width each stream's rows are checked with
int key_of(const BoardSample& s) { return s.board; }
int key_of(const ImuSample& s) { return s.hand; }
template <typename T>
int key_of(const T&) {
  return 0;
}
std::size_t qpos_size_of(const TruthRecord& s) { return static_cast<std::size_t>(s.qpos.size()); }
std::size_t qpos_size_of(const PoseRecord& s) { return static_cast<std::size_t>(s.qpos.size()); }
template <typename T>
std::size_t qpos_size_of(const T&) {
  return 0;
}

RowCheck row_check(Stream stream, const std::string& file, std::size_t qpos_width) {
  const char* key_name = stream == kBoards ? "board" : stream == kImu ? "hand" : nullptr;
  const bool has_qpos = stream == kTruth || stream == kPoses;
  return RowCheck(file, key_name ? 2 : 1, key_name, has_qpos ? qpos_width : 0);
}

template <typename T>
std::string format_stream(Stream stream, const std::vector<T>& samples,
                          const std::vector<std::string>& qpos_names, const std::string& file) {
  CsvWriter w(columns_of(stream, qpos_names));
  RowCheck check = row_check(stream, file, qpos_names.size());
  int line = 1;
  for (const T& s : samples) {
    check.check(s.t, key_of(s), ++line, qpos_size_of(s));
    put_row(w, s);
  }
  return w.take();
}

// ---------------------------------------------------------------------------------------------
// parsing: one function per stream that reads a row

Eigen::Vector3d get_xyz(const CsvReader& r, std::size_t& col) {
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = r.number(col++);
  return v;
}

bool get_flag(const CsvReader& r, std::size_t col) { return r.integer(col, 0, 1) == 1; }

void get_row(const CsvReader& r, BoardSample& s, std::size_t) {
  s.t = r.time(0);
  s.board = static_cast<int>(r.integer(1, 0, kNumBoards - 1));
  for (std::size_t c = 0; c < kNumCorners; ++c) s.load[c] = r.number(2 + c);
}

void get_row(const CsvReader& r, HandSample& s, std::size_t) {
  std::size_t col = 0;
  s.t = r.time(col++);
  s.left = get_xyz(r, col);
  s.right = get_xyz(r, col);
  s.left_valid = get_flag(r, col++);
  s.right_valid = get_flag(r, col++);
}

void get_row(const CsvReader& r, ImuSample& s, std::size_t) {
  std::size_t col = 0;
  s.t = r.time(col++);
  s.hand = static_cast<int>(r.integer(col++, 0, 1));
  s.accel = get_xyz(r, col);
  s.gyro = get_xyz(r, col);
}

void get_row(const CsvReader& r, SkeletonSample& s, std::size_t) {
  std::size_t col = 0;
  s.t = r.time(col++);
  for (std::size_t j = 0; j < kNumSkeletonJoints; ++j) {
    s.pos[j] = get_xyz(r, col);
    s.confidence[j] = r.number(col++);
  }
}

void get_qpos(const CsvReader& r, Eigen::VectorXd& qpos, std::size_t width, std::size_t& col) {
  qpos.resize(static_cast<Eigen::Index>(width));
  for (Eigen::Index i = 0; i < qpos.size(); ++i) qpos[i] = r.number(col++);
}

void get_row(const CsvReader& r, TruthRecord& s, std::size_t qpos_width) {
  std::size_t col = 0;
  s.t = r.time(col++);
  get_qpos(r, s.qpos, qpos_width, col);
  for (Eigen::Vector3d* v :
       {&s.com, &s.p, &s.l, &s.lhand, &s.rhand, &s.lfoot, &s.rfoot, &s.lgrf, &s.rgrf}) {
    *v = get_xyz(r, col);
  }
  s.lcontact = get_flag(r, col++);
  s.rcontact = get_flag(r, col++);
}

void get_row(const CsvReader& r, PoseRecord& s, std::size_t qpos_width) {
  std::size_t col = 0;
  s.t = r.time(col++);
  get_qpos(r, s.qpos, qpos_width, col);
  for (Eigen::Vector3d* v : {&s.com, &s.p, &s.l, &s.lfoot, &s.rfoot}) *v = get_xyz(r, col);
  s.lcontact = get_flag(r, col++);
  s.rcontact = get_flag(r, col++);
  s.flags = static_cast<std::uint32_t>(r.integer(col++, 0, std::numeric_limits<std::uint32_t>::max()));
}

template <typename T>
std::vector<T> parse_stream(Stream stream, const std::string& text, const std::string& file,
                            const std::vector<std::string>& qpos_names,
                            std::vector<SessionWarning>* warnings) {
  CsvReader r(text, file, columns_of(stream, qpos_names));
  const bool keyed = stream == kBoards || stream == kImu;
  const char* key_name = stream == kBoards ? "board" : stream == kImu ? "hand" : nullptr;
  TimeOrder order(keyed ? 2 : 1);
  std::vector<T> out;
  while (r.next()) {
    T s;
    get_row(r, s, qpos_names.size());
    const std::string reason = order.check(key_of(s), s.t, r.line(), key_name);
    if (!reason.empty()) r.fail(reason);
    out.push_back(std::move(s));
  }
  if (warnings) warnings->insert(warnings->end(), r.warnings().begin(), r.warnings().end());
  return out;
}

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

// ---------------------------------------------------------------------------------------------
// files

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) throw SessionError(path.string(), 0, "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw SessionError(path.string(), 0, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw SessionError(path.string(), 0, "read failed");
  return text.str();
}

void write_file(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw SessionError(path.string(), 0, std::string("cannot open for writing: ") +
                                             std::strerror(errno));
  }
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  out.close();
  if (!out) throw SessionError(path.string(), 0, "write failed");
}

// session.json is replaced by rename so that a reader never sees half of it.
void write_meta_file(const fs::path& dir, const SessionMeta& meta) {
  const std::string text = format_session_json(meta);
  const fs::path tmp = dir / "session.json.tmp";
  write_file(tmp, text);
  std::error_code ec;
  fs::rename(tmp, dir / kMetaFile, ec);
  if (ec) throw SessionError((dir / kMetaFile).string(), 0, "cannot replace: " + ec.message());
}

void make_dir(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw SessionError(dir.string(), 0, "cannot create session directory: " + ec.message());
  }
}

// Removes a stream file left from an earlier session in the same directory.
void remove_stale(const fs::path& path) {
  std::error_code ec;
  fs::remove(path, ec);
  if (ec) throw SessionError(path.string(), 0, "cannot remove stale file: " + ec.message());
}

bool listed(const SessionMeta& meta, Stream stream) {
  if (stream >= kTruth) return false;
  return std::find(meta.devices.begin(), meta.devices.end(), kDeviceNames[stream]) !=
         meta.devices.end();
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// public parsers and formatters

std::vector<BoardSample> parse_boards_csv(const std::string& text, const std::string& file) {
  return parse_stream<BoardSample>(kBoards, text, file, {}, nullptr);
}
std::vector<BoardSample> parse_boards_csv(const std::string& text, const std::string& file,
                                          std::vector<SessionWarning>* warnings) {
  return parse_stream<BoardSample>(kBoards, text, file, {}, warnings);
}
std::vector<HandSample> parse_hands_csv(const std::string& text, const std::string& file,
                                        std::vector<SessionWarning>* warnings) {
  return parse_stream<HandSample>(kHands, text, file, {}, warnings);
}
std::vector<ImuSample> parse_imu_csv(const std::string& text, const std::string& file,
                                     std::vector<SessionWarning>* warnings) {
  return parse_stream<ImuSample>(kImu, text, file, {}, warnings);
}
std::vector<SkeletonSample> parse_skeleton_csv(const std::string& text, const std::string& file,
                                               std::vector<SessionWarning>* warnings) {
  return parse_stream<SkeletonSample>(kSkeleton, text, file, {}, warnings);
}
std::vector<TruthRecord> parse_truth_csv(const std::string& text, const std::string& file,
                                         const std::vector<std::string>& qpos_names,
                                         std::vector<SessionWarning>* warnings) {
  return parse_stream<TruthRecord>(kTruth, text, file, qpos_names, warnings);
}
std::vector<PoseRecord> parse_poses_csv(const std::string& text, const std::string& file,
                                        const std::vector<std::string>& qpos_names,
                                        std::vector<SessionWarning>* warnings) {
  return parse_stream<PoseRecord>(kPoses, text, file, qpos_names, warnings);
}

std::string format_boards_csv(const std::vector<BoardSample>& samples, const std::string& file) {
  return format_stream(kBoards, samples, {}, file);
}
std::string format_hands_csv(const std::vector<HandSample>& samples, const std::string& file) {
  return format_stream(kHands, samples, {}, file);
}
std::string format_imu_csv(const std::vector<ImuSample>& samples, const std::string& file) {
  return format_stream(kImu, samples, {}, file);
}
std::string format_skeleton_csv(const std::vector<SkeletonSample>& samples,
                                const std::string& file) {
  return format_stream(kSkeleton, samples, {}, file);
}
std::string format_truth_csv(const std::vector<TruthRecord>& records,
                             const std::vector<std::string>& qpos_names, const std::string& file) {
  return format_stream(kTruth, records, qpos_names, file);
}
std::string format_poses_csv(const std::vector<PoseRecord>& records,
                             const std::vector<std::string>& qpos_names, const std::string& file) {
  return format_stream(kPoses, records, qpos_names, file);
}

std::vector<std::string> session_columns(const std::string& file_name,
                                         const std::vector<std::string>& qpos_names) {
  for (int s = 0; s < kNumStreams; ++s) {
    if (file_name == kStreamFiles[s]) return columns_of(static_cast<Stream>(s), qpos_names);
  }
  throw std::invalid_argument("session_columns: unknown stream file '" + file_name + "'");
}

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

// ---------------------------------------------------------------------------------------------
// whole sessions

void write_session(const fs::path& dir, const Session& session) {
  make_dir(dir);
  const SessionMeta& meta = session.meta;
  const std::vector<std::string>& q = meta.qpos_names;
  write_meta_file(dir, meta);

  // a stream's file is written when it has data or is a listed device
  auto emit = [&](Stream stream, bool non_empty, auto&& format) {
    const fs::path path = dir / kStreamFiles[stream];
    if (non_empty || listed(meta, stream)) {
      write_file(path, format(path.string()));
    } else {
      remove_stale(path);
    }
  };
  emit(kBoards, !session.boards.empty(),
       [&](const std::string& p) { return format_boards_csv(session.boards, p); });
  emit(kHands, !session.hands.empty(),
       [&](const std::string& p) { return format_hands_csv(session.hands, p); });
  emit(kImu, !session.imu.empty(),
       [&](const std::string& p) { return format_imu_csv(session.imu, p); });
  emit(kSkeleton, !session.skeleton.empty(),
       [&](const std::string& p) { return format_skeleton_csv(session.skeleton, p); });
  emit(kTruth, !session.truth.empty(),
       [&](const std::string& p) { return format_truth_csv(session.truth, q, p); });
  emit(kPoses, !session.poses.empty(),
       [&](const std::string& p) { return format_poses_csv(session.poses, q, p); });
}

Session read_session(const fs::path& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw SessionError(dir.string(), 0, "session directory does not exist");
  if (!fs::is_directory(dir, ec)) throw SessionError(dir.string(), 0, "not a directory");

  Session s;
  const fs::path meta_path = dir / kMetaFile;
  if (!fs::exists(meta_path, ec)) {
    throw SessionError(meta_path.string(), 0, "missing: every session directory has session.json");
  }
  s.meta = parse_session_json(read_file(meta_path), meta_path.string());

  // absent files are empty streams unless session.json lists the device
  auto load = [&](Stream stream, auto& out, auto&& parse) {
    const fs::path path = dir / kStreamFiles[stream];
    if (!fs::exists(path, ec)) {
      if (listed(s.meta, stream)) {
        throw SessionError(path.string(), 0,
                           std::string("missing: session.json lists device '") +
                               kDeviceNames[stream] + "'");
      }
      return;
    }
    out = parse(read_file(path), path.string());
  };
  std::vector<SessionWarning>* w = &s.warnings;
  const std::vector<std::string>& q = s.meta.qpos_names;
  load(kBoards, s.boards,
       [&](const std::string& t, const std::string& p) { return parse_boards_csv(t, p, w); });
  load(kHands, s.hands,
       [&](const std::string& t, const std::string& p) { return parse_hands_csv(t, p, w); });
  load(kImu, s.imu,
       [&](const std::string& t, const std::string& p) { return parse_imu_csv(t, p, w); });
  load(kSkeleton, s.skeleton,
       [&](const std::string& t, const std::string& p) { return parse_skeleton_csv(t, p, w); });
  load(kTruth, s.truth,
       [&](const std::string& t, const std::string& p) { return parse_truth_csv(t, p, q, w); });
  load(kPoses, s.poses,
       [&](const std::string& t, const std::string& p) { return parse_poses_csv(t, p, q, w); });
  return s;
}

// ---------------------------------------------------------------------------------------------
// recorder

namespace {

constexpr double kFlushInterval = 1.0;  // s, of sample time or of wall-clock time

// One open stream file of a recorder: rows go to the writer's buffer and reach the file on flush.
struct RecorderStream {
  RecorderStream(Stream stream, const fs::path& path, const std::vector<std::string>& qpos_names)
      : path(path),
        csv(columns_of(stream, qpos_names)),
        check(row_check(stream, path.string(), qpos_names.size())) {}

  fs::path path;
  std::ofstream out;
  CsvWriter csv;
  RowCheck check;
  int line = 1;
  bool any_row = false;
  double last_t = 0;   // time of the last row added
  double flush_t = 0;  // time of the last row when the stream was last flushed (or the first row)
};

}  // namespace

struct SessionRecorder::Impl {
  fs::path dir;
  std::vector<std::string> qpos_names;
  std::array<std::unique_ptr<RecorderStream>, kNumStreams> streams;
  std::chrono::steady_clock::time_point last_flush_wall;

  RecorderStream& open(Stream stream) {
    auto& slot = streams[static_cast<std::size_t>(stream)];
    if (!slot) {
      slot = std::make_unique<RecorderStream>(stream, dir / kStreamFiles[stream], qpos_names);
      slot->out.open(slot->path, std::ios::binary | std::ios::trunc);
      if (!slot->out) {
        throw SessionError(slot->path.string(), 0,
                           std::string("cannot open for writing: ") + std::strerror(errno));
      }
      write_out(*slot);
    }
    return *slot;
  }

  void write_out(RecorderStream& s) {
    const std::string rows = s.csv.take();
    s.out.write(rows.data(), static_cast<std::streamsize>(rows.size()));
    s.out.flush();
    if (!s.out) throw SessionError(s.path.string(), 0, "write failed");
    s.flush_t = s.last_t;
  }

  void flush_all() {
    for (auto& s : streams) {
      if (s) write_out(*s);
    }
    last_flush_wall = std::chrono::steady_clock::now();
  }

  template <typename T>
  void add(Stream stream, const T& sample) {
    RecorderStream& s = open(stream);
    s.check.check(sample.t, key_of(sample), s.line + 1, qpos_size_of(sample));
    put_row(s.csv, sample);
    ++s.line;
    if (!s.any_row) s.flush_t = s.last_t = sample.t;
    s.any_row = true;
    s.last_t = std::max(s.last_t, sample.t);
    // flush when this stream's sample time or the wall clock has moved on a second
    const bool sample_due = s.last_t - s.flush_t >= kFlushInterval;
    const bool wall_due = std::chrono::steady_clock::now() - last_flush_wall >=
                          std::chrono::duration<double>(kFlushInterval);
    if (sample_due || wall_due) flush_all();
  }
};

SessionRecorder::SessionRecorder(const fs::path& dir, const SessionMeta& meta)
    : impl_(std::make_unique<Impl>()) {
  impl_->dir = dir;
  impl_->qpos_names = meta.qpos_names;
  make_dir(dir);
  write_meta_file(dir, meta);
  // a fresh recording: no stream file of an earlier session may stay behind
  for (int s = 0; s < kNumStreams; ++s) {
    if (listed(meta, static_cast<Stream>(s))) {
      impl_->open(static_cast<Stream>(s));
    } else {
      remove_stale(dir / kStreamFiles[s]);
    }
  }
  impl_->last_flush_wall = std::chrono::steady_clock::now();
}

SessionRecorder::~SessionRecorder() {
  // a recorder dropped without finish() still leaves every row it was given on disk
  try {
    impl_->flush_all();
  } catch (const SessionError&) {
    // a destructor must not throw; the rows already flushed stay readable
  }
}

void SessionRecorder::add(const BoardSample& s) { impl_->add(kBoards, s); }
void SessionRecorder::add(const HandSample& s) { impl_->add(kHands, s); }
void SessionRecorder::add(const ImuSample& s) { impl_->add(kImu, s); }
void SessionRecorder::add(const SkeletonSample& s) { impl_->add(kSkeleton, s); }
void SessionRecorder::add(const TruthRecord& s) { impl_->add(kTruth, s); }
void SessionRecorder::add(const PoseRecord& s) { impl_->add(kPoses, s); }

void SessionRecorder::finish(const SessionMeta& meta) {
  const bool has_qpos_file = impl_->streams[kTruth] || impl_->streams[kPoses];
  if (has_qpos_file && meta.qpos_names != impl_->qpos_names) {
    throw SessionError((impl_->dir / kMetaFile).string(), 0,
                       "finish: qpos_names differ from the columns already written");
  }
  impl_->qpos_names = meta.qpos_names;
  // every listed device gets its file, even if no sample came
  for (int s = 0; s < kTruth; ++s) {
    if (listed(meta, static_cast<Stream>(s))) impl_->open(static_cast<Stream>(s));
  }
  impl_->flush_all();
  write_meta_file(impl_->dir, meta);
}

}  // namespace forcecap
