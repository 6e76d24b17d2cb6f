// Scenario files: YAML text to a validated Scenario (format: docs/rig.md, "Scenario format").
// Every key is checked: unknown keys, wrong types, out-of-range values and missing required keys
// are errors that name the file, the 1-based line and the reason.
#include "sim/scenario.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "recon/contract/board_geometry.h"
#include "recon/contract/data_paths.h"
#include "recon/contract/samples.h"
#include "sim/bvh.h"
#include "sim/sensor_models.h"

namespace forcecap {

double Scenario::duration() const {
  double total = calibration_s;
  for (const MotionSegment& segment : motion) total += segment.duration;
  return total;
}

Eigen::Vector3d stance_foot(const Scenario& scenario, const std::array<BoardPose, kNumBoards>& boards,
                            int i) {
  if (!scenario.single_board) {
    const BoardPose& pose = boards[static_cast<std::size_t>(i)];
    return {pose.x, pose.y, kBoardSurfaceHeight};
  }
  // board +x is the board's right: the left foot on its -x side
  const double half = 0.5 * scenario.single_board_foot_separation_m;
  const Eigen::Vector3d at = board_to_world(boards[0], Eigen::Vector3d(i == 0 ? -half : half, 0, 0));
  return {at.x(), at.y(), kBoardSurfaceHeight};
}

const std::vector<PrimitiveSpec>& motion_primitives() {
  static const std::vector<PrimitiveSpec> kPrimitives = {
      {"quiet_stand", 1.0, {{"sway_cm", 0.5, 0.0, 2.0}}, {}},
      {"squat", 2.0, {{"depth", 0.2, 0.02, 0.35}, {"rate", 0.4, 0.05, 1.0}},
       {{"arms", "forward", {"forward", "up"}, false}}},
      {"lean", 2.0,
       {{"amplitude", 10.0, 0.0, 25.0}, {"rate", 0.25, 0.05, 1.0}, {"com_shift", 0.03, 0.0, 0.05}},
       {{"direction", "forward", {"forward", "back", "left", "right"}, true}}},
      {"weight_shift", 2.0, {{"amplitude", 0.3, 0.0, 0.4}, {"rate", 0.25, 0.05, 1.0}}, {}},
      {"arm_swing", 1.0, {{"amplitude", 30.0, 0.0, 60.0}, {"rate", 0.8, 0.1, 1.5}},
       {{"phase", "alternate", {"both", "alternate"}, false}}},
      {"torso_twist", 1.0, {{"amplitude", 20.0, 0.0, 40.0}, {"rate", 0.3, 0.05, 1.0}}, {}},
      {"reach", 2.0, {{"rate", 0.25, 0.05, 0.6}},
       {{"height", "high", {"high", "low"}, false}, {"side", "right", {"left", "right", "both"}, false}}},
      {"one_leg_stand", 5.0, {{"lift", 0.08, 0.03, 0.2}},
       {{"side", "left", {"left", "right"}, false}}},
      {"step_off", 9.0, {},
       {{"side", "left", {"left", "right"}, false}, {"direction", "out", {"out", "back"}, false}}},
      {"freeform", 4.0, {{"segment_s", 3.0, 2.0, 6.0}}, {}},
      {"bvh", 0.5, {{"smooth_s", 0.0, 0.0, 0.2}, {"start_s", 0.0, 0.0, 600.0}},
       {{"file", "", {}, false}, {"map", "", {}, false}}},
  };
  return kPrimitives;
}

const PrimitiveSpec* find_primitive(const std::string& type) {
  for (const PrimitiveSpec& spec : motion_primitives())
    if (spec.type == type) return &spec;
  return nullptr;
}

double segment_param(const MotionSegment& segment, const std::string& name) {
  if (auto it = segment.params.find(name); it != segment.params.end()) return it->second;
  if (const PrimitiveSpec* spec = find_primitive(segment.type))
    for (const PrimitiveParam& p : spec->params)
      if (p.name == name) return p.default_value;
  return 0.0;
}

std::string segment_word(const MotionSegment& segment, const std::string& name) {
  if (auto it = segment.text.find(name); it != segment.text.end()) return it->second;
  if (const PrimitiveSpec* spec = find_primitive(segment.type))
    for (const PrimitiveWord& w : spec->words)
      if (w.name == name) return w.default_value;
  return {};
}

namespace {

constexpr double kMaxSegmentS = 600.0;
constexpr double kMaxMotionS = 3600.0;
constexpr double kDegToRad = M_PI / 180.0;

// the checks of one document, all naming the same file
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const YAML::Node& at, const std::string& reason) const {
    throw ScenarioError(file_, line_of(at), reason);
  }

  static int line_of(const YAML::Node& node) {
    const YAML::Mark mark = node.Mark();
    return mark.is_null() ? 0 : mark.line + 1;
  }

  // a mapping whose keys are all known and unique, with the required ones present
  void check_map(const YAML::Node& node, const std::string& what,
                 const std::vector<std::string>& allowed,
                 const std::vector<std::string>& required) const {
    if (!node.IsMap()) fail(node, what + ": expected a mapping");
    std::set<std::string> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      const std::string key = key_of(it->first, what);
      if (std::find(allowed.begin(), allowed.end(), key) == allowed.end())
        fail(it->first, "unknown key '" + key + "' in " + what + " (expected one of: " +
                            join(allowed) + ")");
      if (!seen.insert(key).second) fail(it->first, "duplicate key '" + key + "' in " + what);
    }
    for (const std::string& key : required)
      if (!seen.count(key)) fail(node, what + ": missing required key '" + key + "'");
  }

  std::string key_of(const YAML::Node& key, const std::string& what) const {
    if (!key.IsScalar()) fail(key, what + ": keys must be plain words");
    return key.Scalar();
  }

  double number(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + ": expected a number");
    double value = 0;
    if (!YAML::convert<double>::decode(node, value) || !std::isfinite(value))
      fail(node, what + ": expected a finite number, got '" + node.Scalar() + "'");
    return value;
  }

  double number_in(const YAML::Node& node, const std::string& what, double lo, double hi) const {
    const double value = number(node, what);
    if (value < lo || value > hi) {
      std::ostringstream os;
      os << what << ": " << value << " is outside [" << lo << ", " << hi << "]";
      fail(node, os.str());
    }
    return value;
  }

  double positive(const YAML::Node& node, const std::string& what, double hi = 1e6) const {
    const double value = number(node, what);
    if (!(value > 0) || value > hi) {
      std::ostringstream os;
      os << what << ": " << value << " must be > 0 and at most " << hi;
      fail(node, os.str());
    }
    return value;
  }

  double non_negative(const YAML::Node& node, const std::string& what, double hi = 1e6) const {
    return number_in(node, what, 0.0, hi);
  }

  bool boolean(const YAML::Node& node, const std::string& what) const {
    bool value = false;
    if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value))
      fail(node, what + ": expected true or false");
    return value;
  }

  std::string word(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) fail(node, what + ": expected a string");
    return node.Scalar();
  }

  Eigen::Vector3d vec3(const YAML::Node& node, const std::string& what, double bound) const {
    if (!node.IsSequence() || node.size() != 3) fail(node, what + ": expected [x, y, z]");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i)
      v(i) = number_in(node[static_cast<std::size_t>(i)], what, -bound, bound);
    return v;
  }

  std::uint64_t seed(const YAML::Node& node) const {
    if (!node.IsScalar()) fail(node, "seed: expected a non-negative integer");
    const std::string& s = node.Scalar();
    if (s.empty() || s.size() > 19 ||
        !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; }))
      fail(node, "seed: expected a non-negative integer below 10^19, got '" + s + "'");
    return std::stoull(s);
  }

  static std::string join(const std::vector<std::string>& words) {
    std::string out;
    for (const std::string& w : words) out += (out.empty() ? "" : ", ") + w;
    return out;
  }

 private:
  std::string file_;
};

void read_subject(const Reader& r, const YAML::Node& node, Subject* subject) {
  r.check_map(node, "subject", {"height", "mass", "sex"}, {"height", "mass", "sex"});
  subject->height = r.number_in(node["height"], "subject.height (m)", 1.2, 2.2);
  subject->mass = r.number_in(node["mass"], "subject.mass (kg)", 30.0, 150.0);
  const std::string sex = r.word(node["sex"], "subject.sex");
  if (sex == "male") {
    subject->sex = Sex::kMale;
  } else if (sex == "female") {
    subject->sex = Sex::kFemale;
  } else {
    r.fail(node["sex"], "subject.sex: expected male or female, got '" + sex + "'");
  }
}

// corners of a board's outer plate in the world xy plane
std::array<Eigen::Vector2d, 4> plate_corners(const BoardPose& pose) {
  const double c = std::cos(pose.yaw - M_PI / 2), s = std::sin(pose.yaw - M_PI / 2);
  std::array<Eigen::Vector2d, 4> out;
  const double hx = kBoardPlateSizeX / 2, hy = kBoardPlateSizeY / 2;
  const double signs[4][2] = {{1, 1}, {1, -1}, {-1, -1}, {-1, 1}};
  for (int i = 0; i < 4; ++i) {
    const double bx = signs[i][0] * hx, by = signs[i][1] * hy;
    out[static_cast<std::size_t>(i)] = {pose.x + c * bx - s * by, pose.y + s * bx + c * by};
  }
  return out;
}

// separating-axis test of two rectangles
bool plates_overlap(const BoardPose& a, const BoardPose& b) {
  const auto ca = plate_corners(a), cb = plate_corners(b);
  for (const auto* rect : {&ca, &cb}) {
    for (int i = 0; i < 2; ++i) {
      const Eigen::Vector2d edge = (*rect)[static_cast<std::size_t>(i + 1)] -
                                   (*rect)[static_cast<std::size_t>(i)];
      const Eigen::Vector2d axis(-edge.y(), edge.x());
      double amin = 1e9, amax = -1e9, bmin = 1e9, bmax = -1e9;
      for (const auto& p : ca) amin = std::min(amin, axis.dot(p)), amax = std::max(amax, axis.dot(p));
      for (const auto& p : cb) bmin = std::min(bmin, axis.dot(p)), bmax = std::max(bmax, axis.dot(p));
      if (amax <= bmin || bmax <= amin) return false;
    }
  }
  return true;
}

BoardPose read_board_pose(const Reader& r, const YAML::Node& pose, const std::string& what,
                          const std::vector<std::string>& extra = {}) {
  std::vector<std::string> allowed = {"x", "y", "yaw"};
  allowed.insert(allowed.end(), extra.begin(), extra.end());
  r.check_map(pose, what, allowed, {"x", "y"});
  BoardPose out;
  out.x = r.number_in(pose["x"], what + ".x (m)", -1.0, 1.0);
  out.y = r.number_in(pose["y"], what + ".y (m)", -1.0, 1.0);
  out.yaw = pose["yaw"] ? r.number_in(pose["yaw"], what + ".yaw (deg)", -180.0, 180.0) * kDegToRad : 0.0;
  return out;
}

// `boards: {single: {x, y, yaw, feet}}`: one board under both feet, the other parked out of reach
void read_single_board(const Reader& r, const YAML::Node& node, Scenario* s) {
  s->single_board = true;
  s->boards[0] = read_board_pose(r, node, "boards.single", {"feet"});
  // the soles (about 10 cm wide) side by side on the 51 cm long axis, apart and on the plate
  if (node["feet"])
    s->single_board_foot_separation_m = r.number_in(node["feet"], "boards.single.feet (m)", 0.12, 0.30);
  s->boards[1] = s->boards[0];
  s->boards[1].y -= kParkedBoardDistanceM;
}

void read_boards(const Reader& r, const YAML::Node& node, Scenario* s) {
  if (node.IsMap() && node["single"]) {
    r.check_map(node, "boards", {"single"}, {"single"});
    read_single_board(r, node["single"], s);
    return;
  }
  r.check_map(node, "boards", {"left", "right", "single"}, {"left", "right"});
  std::array<BoardPose, kNumBoards>* boards = &s->boards;
  const char* names[kNumBoards] = {"left", "right"};
  for (int b = 0; b < kNumBoards; ++b) {
    (*boards)[static_cast<std::size_t>(b)] =
        read_board_pose(r, node[names[b]], std::string("boards.") + names[b]);
  }
  // the feet stand on the board centres: a reachable stance, left on the left, plates apart
  const BoardPose& l = (*boards)[0];
  const BoardPose& rb = (*boards)[1];
  if (!(l.y > rb.y)) r.fail(node, "boards: the left board must be at a larger y than the right one");
  const double span = std::hypot(l.x - rb.x, l.y - rb.y);
  if (span < 0.2 || span > 0.7)
    r.fail(node, "boards: centres must be 0.2 to 0.7 m apart (one foot on each), got " +
                     std::to_string(span));
  if (plates_overlap(l, rb)) r.fail(node, "boards: the two plates overlap");
}

void read_camera(const Reader& r, const YAML::Node& node, CameraPose* camera) {
  r.check_map(node, "camera", {"position", "look_at"}, {"position", "look_at"});
  camera->position = r.vec3(node["position"], "camera.position (m)", 20.0);
  camera->look_at = r.vec3(node["look_at"], "camera.look_at (m)", 20.0);
  if ((camera->position - camera->look_at).norm() < 0.1)
    r.fail(node, "camera: position and look_at must be at least 0.1 m apart");
}

void read_devices(const Reader& r, const YAML::Node& node, SensorConfig* sensors) {
  r.check_map(node, "devices", {"boards", "move", "imu", "kinect"}, {});
  using Field = std::pair<std::string, std::function<void(const YAML::Node&)>>;
  const auto read_fields = [&](const YAML::Node& map, const std::string& what,
                               const std::vector<Field>& fields) {
    std::vector<std::string> names;
    for (const Field& f : fields) names.push_back(f.first);
    r.check_map(map, what, names, {});
    for (const Field& f : fields)
      if (map[f.first]) f.second(map[f.first]);
  };
  if (const YAML::Node n = node["boards"]) {
    BoardNoiseConfig& c = sensors->boards;
    const std::string w = "devices.boards.";
    read_fields(n, "devices.boards", {
        {"median_interval_s", [&](const YAML::Node& v) { c.median_interval_s = r.positive(v, w + "median_interval_s", 1.0); }},
        {"mean_interval_s", [&](const YAML::Node& v) { c.mean_interval_s = r.positive(v, w + "mean_interval_s", 1.0); }},
        {"max_gap_s", [&](const YAML::Node& v) { c.max_gap_s = r.positive(v, w + "max_gap_s", 5.0); }},
        {"sample_noise_n", [&](const YAML::Node& v) { c.sample_noise_n = r.non_negative(v, w + "sample_noise_n", 100.0); }},
        {"quantum_kg", [&](const YAML::Node& v) { c.quantum_kg = r.non_negative(v, w + "quantum_kg", 1.0); }},
        {"gain_error_sd", [&](const YAML::Node& v) { c.gain_error_sd = r.non_negative(v, w + "gain_error_sd", 0.2); }},
        {"offset_error_sd_n", [&](const YAML::Node& v) { c.offset_error_sd_n = r.non_negative(v, w + "offset_error_sd_n", 100.0); }},
        {"dropout_prob", [&](const YAML::Node& v) { c.dropout_prob = r.number_in(v, w + "dropout_prob", 0.0, 0.9); }},
        {"noise_scale", [&](const YAML::Node& v) { c.noise_scale = r.non_negative(v, w + "noise_scale", 100.0); }},
        {"base_jitter_s", [&](const YAML::Node& v) { c.base_jitter_s = r.non_negative(v, w + "base_jitter_s", 1.0); }},
        {"gap_tail_exponent", [&](const YAML::Node& v) { c.gap_tail_exponent = r.number_in(v, w + "gap_tail_exponent", 1.0, 10.0); }},
        {"suppress_unchanged", [&](const YAML::Node& v) { c.suppress_unchanged = r.boolean(v, w + "suppress_unchanged"); }},
    });
    // the timing model's own constraints (sim/sensor_models.cc, solve_board_timing)
    if (c.mean_interval_s < c.median_interval_s)
      r.fail(n, "devices.boards: mean_interval_s must be at least median_interval_s");
    if (c.max_gap_s < c.mean_interval_s)
      r.fail(n, "devices.boards: max_gap_s must be at least mean_interval_s");
    if (!(c.base_jitter_s < c.median_interval_s / 2))
      r.fail(n, "devices.boards: base_jitter_s must be below half of median_interval_s");
    if (!(c.gap_tail_exponent > 1))
      r.fail(n, "devices.boards: gap_tail_exponent must be > 1 (a Pareto tail with a finite mean)");
    if (c.mean_interval_s > c.median_interval_s && !(c.max_gap_s > 2 * c.median_interval_s))
      r.fail(n, "devices.boards: max_gap_s must exceed twice median_interval_s when mean_interval_s "
                "is above median_interval_s (gaps run from 2 x median to max_gap_s)");
    try {
      solve_board_timing(c);
    } catch (const std::invalid_argument& e) {
      r.fail(n, std::string("devices.boards: no timing model fits: ") + e.what());
    }
  }
  if (const YAML::Node n = node["move"]) {
    MoveConfig& c = sensors->move;
    const std::string w = "devices.move.";
    read_fields(n, "devices.move", {
        {"enabled", [&](const YAML::Node& v) { c.enabled = r.boolean(v, w + "enabled"); }},
        {"rate_hz", [&](const YAML::Node& v) { c.rate_hz = r.positive(v, w + "rate_hz", 1000.0); }},
        {"noise_m", [&](const YAML::Node& v) { c.noise_m = r.non_negative(v, w + "noise_m", 0.5); }},
        {"latency_s", [&](const YAML::Node& v) { c.latency_s = r.non_negative(v, w + "latency_s", 1.0); }},
    });
  }
  if (const YAML::Node n = node["imu"]) {
    ImuConfig& c = sensors->imu;
    const std::string w = "devices.imu.";
    read_fields(n, "devices.imu", {
        {"enabled", [&](const YAML::Node& v) { c.enabled = r.boolean(v, w + "enabled"); }},
        {"rate_hz", [&](const YAML::Node& v) { c.rate_hz = r.positive(v, w + "rate_hz", 2000.0); }},
        {"accel_noise", [&](const YAML::Node& v) { c.accel_noise = r.non_negative(v, w + "accel_noise", 10.0); }},
        {"gyro_noise", [&](const YAML::Node& v) { c.gyro_noise = r.non_negative(v, w + "gyro_noise", 10.0); }},
        {"accel_bias_sd", [&](const YAML::Node& v) { c.accel_bias_sd = r.non_negative(v, w + "accel_bias_sd", 10.0); }},
        {"gyro_bias_sd", [&](const YAML::Node& v) { c.gyro_bias_sd = r.non_negative(v, w + "gyro_bias_sd", 10.0); }},
        {"accel_counts_per_g", [&](const YAML::Node& v) { c.accel_counts_per_g = r.positive(v, w + "accel_counts_per_g", 1e5); }},
        {"gyro_slow_range_dps", [&](const YAML::Node& v) { c.gyro_slow_range_dps = r.positive(v, w + "gyro_slow_range_dps", 1e4); }},
        {"gyro_fast_range_dps", [&](const YAML::Node& v) { c.gyro_fast_range_dps = r.positive(v, w + "gyro_fast_range_dps", 1e4); }},
    });
    if (c.gyro_fast_range_dps < c.gyro_slow_range_dps)
      r.fail(n, "devices.imu: gyro_fast_range_dps must be at least gyro_slow_range_dps");
  }
  if (const YAML::Node n = node["kinect"]) {
    KinectConfig& c = sensors->kinect;
    const std::string w = "devices.kinect.";
    read_fields(n, "devices.kinect", {
        {"enabled", [&](const YAML::Node& v) { c.enabled = r.boolean(v, w + "enabled"); }},
        {"rate_hz", [&](const YAML::Node& v) { c.rate_hz = r.positive(v, w + "rate_hz", 1000.0); }},
        {"noise_m", [&](const YAML::Node& v) { c.noise_m = r.non_negative(v, w + "noise_m", 1.0); }},
        {"latency_s", [&](const YAML::Node& v) { c.latency_s = r.non_negative(v, w + "latency_s", 1.0); }},
        {"crouch_failure", [&](const YAML::Node& v) { c.crouch_failure = r.boolean(v, w + "crouch_failure"); }},
        {"overlap_failure", [&](const YAML::Node& v) { c.overlap_failure = r.boolean(v, w + "overlap_failure"); }},
        {"crouch_drop_fraction", [&](const YAML::Node& v) { c.crouch_drop_fraction = r.number_in(v, w + "crouch_drop_fraction", 0.0, 1.0); }},
        {"crouch_pull", [&](const YAML::Node& v) { c.crouch_pull = r.number_in(v, w + "crouch_pull", 0.0, 1.0); }},
        {"focal_px", [&](const YAML::Node& v) { c.focal_px = r.positive(v, w + "focal_px", 1e5); }},
        {"torso_radius_m", [&](const YAML::Node& v) { c.torso_radius_m = r.positive(v, w + "torso_radius_m", 1.0); }},
        {"limb_radius_m", [&](const YAML::Node& v) { c.limb_radius_m = r.positive(v, w + "limb_radius_m", 1.0); }},
        {"overlap_merge_depth_m", [&](const YAML::Node& v) { c.overlap_merge_depth_m = r.non_negative(v, w + "overlap_merge_depth_m", 2.0); }},
    });
    if (!(c.crouch_drop_fraction > 0 && c.crouch_drop_fraction < 1))
      r.fail(n, "devices.kinect: crouch_drop_fraction must be strictly between 0 and 1");
  }
}

// A bvh segment's duration against its clip's length: the whole clip when no duration is given
// (the clip must then be readable), a note when the duration cuts the clip or holds its last
// frame. A clip that cannot be read while a duration is given is left to make_reference, which
// names the reason.
void fit_bvh_duration(const Reader& r, const YAML::Node& node, const std::filesystem::path& file,
                      MotionSegment* segment, std::vector<std::string>* notes) {
  const std::string clip_word = segment->text.at("file");
  double length = -1;
  std::string why;
  std::optional<BvhClip> whole;
  try {
    whole = load_bvh(resolve_clip_path(file.parent_path(), clip_word));
  } catch (const std::exception& e) {
    why = e.what();
  }
  const std::string what = "bvh segment (clip " + clip_word + ")";
  const double start_s = segment_param(*segment, "start_s");
  std::string played = "clip";  // what is played: the clip, or its part from start_s
  if (whole) {
    try {
      const BvhClip clip = clip_from(*whole, start_s);
      length = clip.duration_s();
      if (clip.start_s > 0) {
        std::ostringstream os;  // the clip frame the segment starts at, not the time as written
        os.precision(4);
        os << "clip from " << clip.start_s << " s";
        played = os.str();
      }
    } catch (const std::invalid_argument& e) {
      r.fail(node, what + ": start_s: " + e.what());
    }
  }
  if (!node["duration"]) {
    if (length < 0) r.fail(node, what + ": no duration is given and the clip cannot be read to play it whole: " + why);
    const double shortest = find_primitive("bvh")->min_duration;
    if (length < shortest || length > kMaxSegmentS) {
      std::ostringstream reason;
      reason << what << ": the " << played << " is " << length << " s long; a bvh segment lasts " << shortest << " to "
             << kMaxSegmentS << " s (give a duration)";
      r.fail(node, reason.str());
    }
    segment->duration = length;
    return;
  }
  constexpr double kSameS = 0.005;  // half a reference frame
  if (length < 0 || std::abs(segment->duration - length) <= kSameS) return;
  std::ostringstream os;
  os.precision(4);  // 7.4 s, not 7.39999 s (the frame time is rounded in the file)
  os << file.string() << ":" << segment->line << ": " << what << ": ";
  if (segment->duration < length) {
    os << "the duration " << segment->duration << " s cuts the " << length << " s " << played
       << " (the rest is not played)";
  } else {
    os << "the duration " << segment->duration << " s is longer than the " << length
       << " s " << played << " (its last frame is held for " << segment->duration - length << " s)";
  }
  notes->push_back(os.str());
}

// `variation: off` / `on`, or a mapping of sizes (docs/rig.md, "Body variation")
void read_variation(const Reader& r, const YAML::Node& key, const YAML::Node& node,
                    BodyVariationConfig* v) {
  if (node.IsNull()) r.fail(key, "variation: expected off, on or a mapping of sizes, got nothing");
  if (node.IsScalar()) {
    bool on = false;
    if (!YAML::convert<bool>::decode(node, on))
      r.fail(node, "variation: expected off, on or a mapping of sizes, got '" + node.Scalar() + "'");
    v->enabled = on;
    return;
  }
  r.check_map(node, "variation",
              {"segment_length", "mass", "com", "foot_length", "hand_offset", "board_position", "board_yaw"},
              {});
  v->enabled = true;
  const std::vector<std::tuple<const char*, const char*, double, double*>> sizes = {
      {"segment_length", "fraction", 0.15, &v->segment_length},
      {"mass", "fraction", 0.4, &v->mass},
      {"com", "fraction of the segment length", 0.1, &v->com},
      {"foot_length", "fraction", 0.15, &v->foot_length},
      {"hand_offset", "m", 0.05, &v->hand_offset},
      {"board_position", "m", 0.03, &v->board_position},
      {"board_yaw", "deg", 5.0, &v->board_yaw_deg}};
  for (const auto& [key, unit, hi, out] : sizes) {
    if (const YAML::Node n = node[key])
      *out = r.number_in(n, std::string("variation.") + key + " (" + unit + ")", 0.0, hi);
  }
}

MotionSegment read_segment(const Reader& r, const YAML::Node& node, std::size_t index,
                           const std::filesystem::path& file, std::vector<std::string>* notes) {
  const std::string what = "motion[" + std::to_string(index) + "]";
  if (!node.IsMap()) r.fail(node, what + ": expected a mapping such as {type: squat, duration: 6}");
  MotionSegment segment;
  segment.line = Reader::line_of(node);
  const YAML::Node type_node = node["type"];
  if (!type_node) r.fail(node, what + ": missing required key 'type'");
  segment.type = r.word(type_node, what + ".type");
  const PrimitiveSpec* spec = find_primitive(segment.type);
  if (spec == nullptr) {
    std::vector<std::string> types;
    for (const PrimitiveSpec& s : motion_primitives()) types.push_back(s.type);
    r.fail(type_node, what + ": unknown motion type '" + segment.type + "' (expected one of: " +
                          Reader::join(types) + ")");
  }

  // the keys this primitive accepts
  std::vector<std::string> allowed = {"type", "duration"};
  for (const PrimitiveParam& p : spec->params) allowed.push_back(p.name);
  for (const PrimitiveWord& w : spec->words) allowed.push_back(w.name);
  // a bvh segment without a duration plays its whole clip
  const bool bvh = segment.type == "bvh";
  r.check_map(node, what + " (" + segment.type + ")", allowed,
              bvh ? std::vector<std::string>{"type"} : std::vector<std::string>{"type", "duration"});

  const std::string where = what + " (" + segment.type + ").";
  if (node["duration"]) {
    segment.duration = r.positive(node["duration"], where + "duration (s)", kMaxSegmentS);
    if (segment.duration < spec->min_duration)
      r.fail(node["duration"], where + "duration must be at least " +
                                   std::to_string(spec->min_duration) + " s for " + segment.type);
  }
  for (const PrimitiveParam& p : spec->params)
    if (const YAML::Node v = node[p.name])
      segment.params[p.name] = r.number_in(v, where + p.name, p.min, p.max);
  for (const PrimitiveWord& w : spec->words) {
    const YAML::Node v = node[w.name];
    if (!v) {
      if (w.default_value.empty()) r.fail(node, where + " missing required key '" + w.name + "'");
      continue;
    }
    double angle = 0;
    if (w.numeric_ok && v.IsScalar() && YAML::convert<double>::decode(v, angle)) {
      segment.params[w.name] = r.number_in(v, where + w.name + " (deg)", -360.0, 360.0);
      continue;
    }
    const std::string value = r.word(v, where + w.name);
    if (!w.allowed.empty() && std::find(w.allowed.begin(), w.allowed.end(), value) == w.allowed.end())
      r.fail(v, where + w.name + ": expected one of " + Reader::join(w.allowed) +
                    (w.numeric_ok ? " or an angle in degrees" : "") + ", got '" + value + "'");
    if (value.empty()) r.fail(v, where + w.name + ": must not be empty");
    segment.text[w.name] = value;
  }
  if (bvh) fit_bvh_duration(r, node, file, &segment, notes);
  return segment;
}

Scenario read_document(const Reader& r, const YAML::Node& root, const std::filesystem::path& file) {
  if (!root.IsMap()) r.fail(root, "a scenario must be a mapping of keys (name, subject, motion, ...)");
  r.check_map(root, "the scenario",
              {"name", "seed", "subject", "boards", "camera", "calibration", "timestep", "friction", "devices",
               "motion", "thresholds", "variation"},
              {"name", "subject", "motion"});
  Scenario s;
  s.file = file;
  s.name = r.word(root["name"], "name");
  if (s.name.empty() || !std::all_of(s.name.begin(), s.name.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '-';
      }))
    r.fail(root["name"], "name: use letters, digits, '_' and '-' only, got '" + s.name + "'");
  if (root["seed"]) s.seed = r.seed(root["seed"]);
  read_subject(r, root["subject"], &s.subject);
  if (root["boards"]) read_boards(r, root["boards"], &s);
  if (root["camera"]) read_camera(r, root["camera"], &s.camera);
  if (root["calibration"])
    s.calibration_s = r.number_in(root["calibration"], "calibration (s of T-pose)", 0.5, 60.0);
  if (root["friction"]) s.friction = r.number_in(root["friction"], "friction", 0.01, 3.0);
  if (root["timestep"]) {
    s.timestep = r.number(root["timestep"], "timestep (s)");
    if (!(s.timestep >= 1e-5 && s.timestep <= 0.002))
      r.fail(root["timestep"], "timestep (s): " + root["timestep"].Scalar() +
                                   " is outside [0.00001, 0.002]");
  }
  if (root["devices"]) read_devices(r, root["devices"], &s.sensors);
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (it->first.Scalar() == "variation") read_variation(r, it->first, it->second, &s.variation);
  }

  // motion: a non-empty list of segments
  const YAML::Node motion = root["motion"];
  if (!motion.IsSequence() || motion.size() == 0)
    r.fail(motion, "motion: expected a non-empty list of segments");
  double total = 0;
  for (std::size_t i = 0; i < motion.size(); ++i) {
    s.motion.push_back(read_segment(r, motion[i], i, file, &s.notes));
    total += s.motion.back().duration;
  }
  if (total > kMaxMotionS) r.fail(motion, "motion: longer than 3600 s in total");

  // thresholds: metric name -> non-negative number
  if (const YAML::Node th = root["thresholds"]) {
    if (!th.IsMap()) r.fail(th, "thresholds: expected a mapping of metric name to number");
    for (auto it = th.begin(); it != th.end(); ++it) {
      const std::string key = r.key_of(it->first, "thresholds");
      if (key.empty()) r.fail(it->first, "thresholds: empty metric name");
      if (s.thresholds.count(key)) r.fail(it->first, "duplicate key '" + key + "' in thresholds");
      s.thresholds[key] = r.non_negative(it->second, "thresholds." + key, 1e9);
    }
  }
  return s;
}

}  // namespace

Scenario parse_scenario(const std::string& text, const std::filesystem::path& file) {
  const Reader reader(file.string());
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file.string(), e.mark.is_null() ? 0 : e.mark.line + 1,
                        "YAML syntax: " + e.msg);
  }
  if (!root.IsDefined() || root.IsNull()) throw ScenarioError(file.string(), 1, "empty scenario");
  try {
    return read_document(reader, root, file);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(file.string(), e.mark.is_null() ? 0 : e.mark.line + 1, e.msg);
  }
}

Scenario load_scenario(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw ScenarioError(file.string(), 0, "cannot open the scenario file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError(file.string(), 0, "cannot read the scenario file");
  return parse_scenario(text.str(), file);
}

std::vector<std::filesystem::path> list_suite(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw ScenarioError(dir.string(), 0, "not a directory of scenarios");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") files.push_back(entry.path());
  if (ec) throw ScenarioError(dir.string(), 0, "cannot list the directory: " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace forcecap
