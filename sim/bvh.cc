// BVH parsing, joint maps and retargeting to the humanoid (method: docs/bvh.md).
#include "sim/bvh.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include <mujoco/mujoco.h>

#include "recon/body/mjcf.h"

namespace forcecap {

namespace {

constexpr int kMaxDepth = 256;
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// a whitespace-separated token and the line it starts on
struct Token {
  std::string_view text;
  int line = 0;
};

// reads tokens of the hierarchy, counting lines
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& file) : text_(text), file_(file) {}

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }
  Token next(const char* what) {
    skip_space();
    if (pos_ >= text_.size()) fail(line_, std::string("unexpected end of file, expected ") + what);
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return {text_.substr(start, pos_ - start), line_};
  }
  void expect(std::string_view word) {
    const Token t = next(std::string(word).c_str());
    if (t.text != word) {
      fail(t.line, "expected '" + std::string(word) + "', found '" + std::string(t.text) + "'");
    }
  }
  // the text after the current position, starting at the next line
  std::string_view rest_after_line(int* first_line) {
    while (pos_ < text_.size() && text_[pos_] != '\n') {
      if (!is_space(text_[pos_])) {
        fail(line_, "unexpected text after the frame time");
      }
      ++pos_;
    }
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    *first_line = line_;
    return text_.substr(pos_);
  }
  int line() const { return line_; }
  [[noreturn]] void fail(int line, const std::string& reason) const {
    throw BvhError(file_, line, reason);
  }

 private:
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  const std::string& file_;
  size_t pos_ = 0;
  int line_ = 1;
};

std::string show(std::string_view s) {
  std::string out(s.substr(0, 40));
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 32 || static_cast<unsigned char>(c) > 126) c = '?';
  }
  return s.size() > 40 ? out + "..." : out;
}

bool parse_double(std::string_view s, double* value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && end == s.data() + s.size() && std::isfinite(*value);
}

bool parse_int(std::string_view s, long long* value) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && end == s.data() + s.size() && !s.empty();
}

double number(Lexer& lex, const char* what) {
  const Token t = lex.next(what);
  double v = 0;
  if (!parse_double(t.text, &v)) {
    lex.fail(t.line, std::string("expected a number for ") + what + ", found '" + show(t.text) +
                         "'");
  }
  return v;
}

Eigen::Vector3d read_offset(Lexer& lex) {
  lex.expect("OFFSET");
  Eigen::Vector3d o;
  for (int i = 0; i < 3; ++i) o[i] = number(lex, "OFFSET");
  return o;
}

bool channel_from_name(std::string_view s, BvhChannel* c) {
  static const std::array<std::pair<std::string_view, BvhChannel>, 6> kNames{{
      {"Xposition", BvhChannel::kXposition}, {"Yposition", BvhChannel::kYposition},
      {"Zposition", BvhChannel::kZposition}, {"Xrotation", BvhChannel::kXrotation},
      {"Yrotation", BvhChannel::kYrotation}, {"Zrotation", BvhChannel::kZrotation}}};
  for (const auto& [name, channel] : kNames) {
    if (s == name) {
      *c = channel;
      return true;
    }
  }
  return false;
}

// parses "name { OFFSET CHANNELS children }" after ROOT or JOINT
void parse_joint(Lexer& lex, BvhClip& clip, int parent, int depth, int* channels) {
  if (depth > kMaxDepth) lex.fail(lex.line(), "hierarchy nested deeper than 256 joints");
  const Token name = lex.next("a joint name");
  if (name.text == "{" || name.text == "}") lex.fail(name.line, "missing joint name");
  for (const BvhJoint& j : clip.joints) {
    if (j.name == name.text) lex.fail(name.line, "duplicate joint name '" + show(name.text) + "'");
  }
  BvhJoint joint;
  joint.name = std::string(name.text);
  joint.parent = parent;
  joint.line = name.line;
  lex.expect("{");
  joint.offset = read_offset(lex);
  lex.expect("CHANNELS");
  const Token count = lex.next("a channel count");
  long long n = 0;
  if (!parse_int(count.text, &n) || n < 0 || n > 6) {
    lex.fail(count.line, "channel count must be 0..6, found '" + show(count.text) + "'");
  }
  for (long long i = 0; i < n; ++i) {
    const Token c = lex.next("a channel name");
    BvhChannel channel{};
    if (!channel_from_name(c.text, &channel)) {
      lex.fail(c.line, "unknown channel '" + show(c.text) + "'");
    }
    if (std::find(joint.channels.begin(), joint.channels.end(), channel) != joint.channels.end()) {
      lex.fail(c.line, "repeated channel '" + show(c.text) + "'");
    }
    joint.channels.push_back(channel);
  }
  joint.first_channel = *channels;
  *channels += static_cast<int>(n);
  const int self = static_cast<int>(clip.joints.size());
  clip.joints.push_back(std::move(joint));

  // children until the closing brace
  for (;;) {
    const Token t = lex.next("JOINT, End Site or '}'");
    if (t.text == "}") return;
    if (t.text == "JOINT") {
      parse_joint(lex, clip, self, depth + 1, channels);
    } else if (t.text == "End") {
      lex.expect("Site");
      BvhJoint end;
      end.name = clip.joints[self].name + "/End";
      end.parent = self;
      end.end_site = true;
      end.line = t.line;
      end.first_channel = *channels;
      lex.expect("{");
      end.offset = read_offset(lex);
      lex.expect("}");
      clip.joints.push_back(std::move(end));
    } else {
      lex.fail(t.line, "expected JOINT, End Site or '}', found '" + show(t.text) + "'");
    }
  }
}

// splits one line into tokens
void split_line(std::string_view line, std::vector<std::string_view>* out) {
  out->clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) out->push_back(line.substr(start, i - start));
  }
}

Eigen::Vector3d channel_axis(BvhChannel c) {
  switch (c) {
    case BvhChannel::kXposition:
    case BvhChannel::kXrotation:
      return Eigen::Vector3d::UnitX();
    case BvhChannel::kYposition:
    case BvhChannel::kYrotation:
      return Eigen::Vector3d::UnitY();
    case BvhChannel::kZposition:
    case BvhChannel::kZrotation:
      return Eigen::Vector3d::UnitZ();
  }
  return Eigen::Vector3d::UnitX();
}

bool is_rotation(BvhChannel c) {
  return c == BvhChannel::kXrotation || c == BvhChannel::kYrotation ||
         c == BvhChannel::kZrotation;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw BvhError(path.string(), 0, "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

int BvhClip::find_joint(const std::string& name) const {
  for (size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Eigen::Quaterniond BvhClip::local_rotation(int frame, int joint) const {
  const BvhJoint& j = joints[static_cast<size_t>(joint)];
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (size_t c = 0; c < j.channels.size(); ++c) {
    if (!is_rotation(j.channels[c])) continue;
    const double deg = frames(frame, j.first_channel + static_cast<int>(c));
    q = q * Eigen::Quaterniond(Eigen::AngleAxisd(deg * kDegToRad, channel_axis(j.channels[c])));
  }
  return q.normalized();
}

Eigen::Vector3d BvhClip::local_translation(int frame, int joint) const {
  const BvhJoint& j = joints[static_cast<size_t>(joint)];
  Eigen::Vector3d t = j.offset;
  for (size_t c = 0; c < j.channels.size(); ++c) {
    if (is_rotation(j.channels[c])) continue;
    const int axis = j.channels[c] == BvhChannel::kXposition   ? 0
                     : j.channels[c] == BvhChannel::kYposition ? 1
                                                               : 2;
    t[axis] = frames(frame, j.first_channel + static_cast<int>(c));
  }
  return t;
}

std::vector<Eigen::Isometry3d> BvhClip::global_poses(int frame) const {
  std::vector<Eigen::Isometry3d> poses(joints.size(), Eigen::Isometry3d::Identity());
  for (size_t i = 0; i < joints.size(); ++i) {
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    if (frame < 0) {
      local.translation() = joints[i].offset;
    } else {
      local.translation() = local_translation(frame, static_cast<int>(i));
      local.linear() = local_rotation(frame, static_cast<int>(i)).toRotationMatrix();
    }
    const int p = joints[i].parent;
    poses[i] = p < 0 ? local : poses[static_cast<size_t>(p)] * local;
  }
  return poses;
}

double BvhClip::rest_height(int up_axis) const {
  const std::vector<Eigen::Isometry3d> rest = global_poses(-1);
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (const Eigen::Isometry3d& p : rest) {
    lo = std::min(lo, p.translation()[up_axis]);
    hi = std::max(hi, p.translation()[up_axis]);
  }
  return rest.empty() ? 0.0 : hi - lo;
}

BvhClip parse_bvh(const std::string& text, const std::string& file) {
  BvhClip clip;
  clip.file = file;
  Lexer lex(text, file);

  // hierarchy
  lex.expect("HIERARCHY");
  lex.expect("ROOT");
  int channels = 0;
  parse_joint(lex, clip, -1, 0, &channels);
  const Token motion = lex.next("MOTION");
  if (motion.text == "ROOT") lex.fail(motion.line, "only one ROOT is supported");
  if (motion.text != "MOTION") {
    lex.fail(motion.line, "expected MOTION after the hierarchy, found '" + show(motion.text) + "'");
  }
  if (channels == 0) lex.fail(motion.line, "the hierarchy declares no channels");

  // frame count and frame time
  const Token frames_kw = lex.next("Frames:");
  if (frames_kw.text != "Frames:") {
    lex.fail(frames_kw.line, "expected 'Frames:', found '" + show(frames_kw.text) + "'");
  }
  const Token count = lex.next("a frame count");
  long long declared = 0;
  if (!parse_int(count.text, &declared) || declared < 0 ||
      declared > std::numeric_limits<int>::max()) {
    lex.fail(count.line, "bad frame count '" + show(count.text) + "'");
  }
  lex.expect("Frame");
  lex.expect("Time:");
  const Token ft = lex.next("a frame time");
  if (!parse_double(ft.text, &clip.frame_time) || clip.frame_time <= 0 ||
      clip.frame_time > 10) {
    lex.fail(ft.line, "frame time must be a number in (0, 10] s, found '" + show(ft.text) + "'");
  }

  // frame lines: counted before anything is allocated from the declared count
  int line = 0;
  const std::string_view body = lex.rest_after_line(&line);
  std::vector<std::pair<std::string_view, int>> lines;
  {
    size_t start = 0;
    int n = line;
    while (start < body.size()) {
      size_t end = body.find('\n', start);
      if (end == std::string_view::npos) end = body.size();
      const std::string_view l = body.substr(start, end - start);
      if (std::any_of(l.begin(), l.end(), [](char c) { return !is_space(c); })) {
        if (static_cast<long long>(lines.size()) == declared) {
          lex.fail(n, "more frame lines than the " + std::to_string(declared) + " declared");
        }
        lines.emplace_back(l, n);
      }
      start = end + 1;
      ++n;
    }
  }
  if (static_cast<long long>(lines.size()) != declared) {
    lex.fail(count.line, "declared " + std::to_string(declared) + " frames but the file has " +
                             std::to_string(lines.size()));
  }
  clip.frames.resize(static_cast<Eigen::Index>(declared), channels);
  std::vector<std::string_view> values;
  for (size_t f = 0; f < lines.size(); ++f) {
    split_line(lines[f].first, &values);
    if (static_cast<int>(values.size()) != channels) {
      lex.fail(lines[f].second, "frame " + std::to_string(f) + " has " +
                                    std::to_string(values.size()) + " values, expected " +
                                    std::to_string(channels));
    }
    for (int c = 0; c < channels; ++c) {
      double v = 0;
      if (!parse_double(values[static_cast<size_t>(c)], &v)) {
        lex.fail(lines[f].second, "value " + std::to_string(c + 1) + " is not a number: '" +
                                      show(values[static_cast<size_t>(c)]) + "'");
      }
      clip.frames(static_cast<Eigen::Index>(f), c) = v;
    }
  }
  return clip;
}

BvhClip load_bvh(const std::filesystem::path& path) {
  return parse_bvh(read_file(path), path.string());
}

double metres_per_unit(BvhUnits units) {
  switch (units) {
    case BvhUnits::kMetres:
      return 1.0;
    case BvhUnits::kCentimetres:
      return 0.01;
    case BvhUnits::kInches:
      return 0.0254;
  }
  return 1.0;
}

BvhUnits detect_units(double rest_height, const std::string& file) {
  if (rest_height >= 0.5 && rest_height < 3.0) return BvhUnits::kMetres;
  if (rest_height >= 3.0 && rest_height < 100.0) return BvhUnits::kInches;
  if (rest_height >= 100.0 && rest_height <= 300.0) return BvhUnits::kCentimetres;
  throw BvhError(file, 0, "cannot tell the units of a skeleton " + std::to_string(rest_height) +
                              " units tall; give 'units:' in the joint map");
}

const std::vector<std::string>& humanoid_joint_groups() {
  static const std::vector<std::string> kGroups{
      "root",      "lumbar", "thoracic", "neck",  "lshoulder", "lelbow", "lhip",
      "lknee",     "lankle", "rshoulder", "relbow", "rhip",    "rknee",  "rankle"};
  return kGroups;
}

const JointMapEntry* JointMap::find(const std::string& humanoid) const {
  for (const JointMapEntry& e : entries) {
    if (e.humanoid == humanoid) return &e;
  }
  return nullptr;
}

JointMap parse_joint_map(const std::string& text, const std::string& file) {
  JointMap map;
  map.file = file;
  int up_line = 0;
  int forward_line = 0;
  std::vector<std::string_view> tokens;
  size_t start = 0;
  int n = 1;
  const std::string_view all(text);
  while (start <= all.size()) {
    size_t end = all.find('\n', start);
    if (end == std::string_view::npos) end = all.size();
    std::string_view line = all.substr(start, end - start);
    const size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    split_line(line, &tokens);
    const auto fail = [&](const std::string& reason) { throw BvhError(file, n, reason); };

    // options "key: value", else "humanoid_joint bvh_joint"
    if (!tokens.empty() && tokens[0].back() == ':') {
      if (tokens.size() != 2) fail("expected 'key: value'");
      const std::string_view key = tokens[0];
      const std::string_view value = tokens[1];
      if (key == "up:") {
        if (value == "y") {
          map.up_axis = 1;
        } else if (value == "z") {
          map.up_axis = 2;
        } else {
          fail("up must be y or z, found '" + show(value) + "'");
        }
        up_line = n;
      } else if (key == "forward:") {
        static const std::array<std::pair<std::string_view, Eigen::Vector3d>, 6> kDirs{
            {{"x", Eigen::Vector3d::UnitX()},
             {"-x", -Eigen::Vector3d::UnitX()},
             {"y", Eigen::Vector3d::UnitY()},
             {"-y", -Eigen::Vector3d::UnitY()},
             {"z", Eigen::Vector3d::UnitZ()},
             {"-z", -Eigen::Vector3d::UnitZ()}}};
        const auto it = std::find_if(kDirs.begin(), kDirs.end(),
                                     [&](const auto& d) { return d.first == value; });
        if (it == kDirs.end()) fail("forward must be x, -x, y, -y, z or -z");
        map.forward = it->second;
        forward_line = n;
      } else if (key == "units:") {
        if (value == "m") {
          map.units = BvhUnits::kMetres;
        } else if (value == "cm") {
          map.units = BvhUnits::kCentimetres;
        } else if (value == "in") {
          map.units = BvhUnits::kInches;
        } else if (value == "auto") {
          map.units.reset();
        } else {
          fail("units must be m, cm, in or auto, found '" + show(value) + "'");
        }
      } else {
        fail("unknown option '" + show(key) + "'");
      }
    } else if (!tokens.empty()) {
      if (tokens.size() != 2) fail("expected 'humanoid_joint bvh_joint'");
      const std::vector<std::string>& groups = humanoid_joint_groups();
      const std::string humanoid(tokens[0]);
      if (std::find(groups.begin(), groups.end(), humanoid) == groups.end()) {
        fail("unknown humanoid joint '" + show(tokens[0]) + "'");
      }
      if (map.find(humanoid) != nullptr) fail("humanoid joint '" + humanoid + "' mapped twice");
      for (const JointMapEntry& e : map.entries) {
        if (e.bvh == tokens[1]) fail("BVH joint '" + show(tokens[1]) + "' mapped twice");
      }
      map.entries.push_back({humanoid, std::string(tokens[1]), n});
    }
    start = end + 1;
    ++n;
  }
  if (map.forward && std::abs((*map.forward)[map.up_axis]) > 0.5) {
    throw BvhError(file, std::max(up_line, forward_line), "forward lies along the up axis");
  }
  return map;
}

JointMap load_joint_map(const std::filesystem::path& path) {
  return parse_joint_map(read_file(path), path.string());
}

namespace {

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};

// the humanoid's MuJoCo model, loaded from its standalone MJCF
std::unique_ptr<mjModel, ModelDeleter> load_humanoid(const Humanoid& humanoid) {
  std::string error;
  mjModel* m = compile_mjcf(standalone_mjcf(humanoid), "humanoid.xml", &error);
  if (m == nullptr) throw std::invalid_argument("retarget_bvh: humanoid model: " + error);
  return std::unique_ptr<mjModel, ModelDeleter>(m);
}

// one body of the humanoid and how it is driven
struct RigBody {
  int parent = -1;            // index in the rig (parents first), -1 for the pelvis
  bool root = false;
  std::vector<int> hinges;    // model joint ids, in the body's order
  std::vector<Eigen::Vector3d> axes;  // their world axes at qpos zero
  Eigen::Vector3d rest_dir = Eigen::Vector3d::UnitZ();  // the segment direction at qpos zero
  int bvh = -1;               // the driving BVH joint, -1 when unmapped
  Eigen::Matrix3d align = Eigen::Matrix3d::Identity();  // humanoid rest -> BVH rest
};

Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// angles about the body's hinge axes (applied in order) that best reproduce local rotation l
std::vector<double> decompose(const Eigen::Matrix3d& l, const RigBody& body) {
  const size_t n = body.hinges.size();
  std::vector<double> q(n, 0.0);
  if (n == 1) {
    // the angle about the axis that carries the segment closest to its target direction
    const Eigen::Vector3d& a = body.axes[0];
    const Eigen::Vector3d h = body.rest_dir - a * a.dot(body.rest_dir);
    const Eigen::Vector3d target = l * body.rest_dir;
    const Eigen::Vector3d t = target - a * a.dot(target);
    if (h.norm() > 1e-6 && t.norm() > 1e-6) {
      q[0] = std::atan2(a.dot(h.cross(t)), h.dot(t));
    } else {
      const Eigen::Quaterniond r(l);
      q[0] = 2.0 * std::atan2(a.dot(r.vec()), r.w());
    }
    return q;
  }
  Eigen::Matrix3d basis;
  basis.col(0) = body.axes[0];
  basis.col(1) = body.axes[1];
  basis.col(2) = n == 3 ? body.axes[2] : body.axes[0].cross(body.axes[1]);
  double sign = 1.0;
  if (basis.determinant() < 0) {
    basis.col(2) = -basis.col(2);
    sign = -1.0;
  }
  // l = Rx(q0) Ry(q1) Rz(q2) in the basis of the axes
  const Eigen::Matrix3d m = basis.transpose() * l * basis;
  q[1] = std::asin(std::clamp(m(0, 2), -1.0, 1.0));
  q[0] = std::atan2(-m(1, 2), m(2, 2));
  if (n == 3) q[2] = sign * std::atan2(-m(0, 1), m(0, 0));
  return q;
}

bool is_descendant(const BvhClip& clip, int joint, int ancestor) {
  for (int j = clip.joints[static_cast<size_t>(joint)].parent; j >= 0;
       j = clip.joints[static_cast<size_t>(j)].parent) {
    if (j == ancestor) return true;
  }
  return false;
}

std::string group_of(const std::string& joint) {
  if (joint.size() > 2 && joint[joint.size() - 2] == '_') {
    const char c = joint.back();
    if (c == 'x' || c == 'y' || c == 'z') return joint.substr(0, joint.size() - 2);
  }
  return joint;
}

}  // namespace

std::vector<Eigen::VectorXd> retarget_bvh(const BvhClip& clip, const JointMap& map,
                                          const Humanoid& humanoid, double dt_out) {
  if (!(dt_out > 0) || !std::isfinite(dt_out)) {
    throw std::invalid_argument("retarget_bvh: dt_out must be positive");
  }
  if (clip.num_frames() == 0) throw BvhError(clip.file, 0, "the clip has no frames");
  const double duration = clip.frame_time * (clip.num_frames() - 1);
  if (duration / dt_out > 1e7) throw std::invalid_argument("retarget_bvh: too many output frames");

  // mapped BVH joints (the root defaults to the hierarchy's root)
  const auto bvh_joint = [&](const std::string& group) -> int {
    const JointMapEntry* e = map.find(group);
    if (e == nullptr) return group == "root" ? 0 : -1;
    const int j = clip.find_joint(e->bvh);
    if (j < 0) throw BvhError(map.file, e->line, "no joint '" + e->bvh + "' in " + clip.file);
    if (clip.joints[static_cast<size_t>(j)].end_site) {
      throw BvhError(map.file, e->line, "'" + e->bvh + "' is an End Site");
    }
    return j;
  };
  if (!map.units) detect_units(clip.rest_height(map.up_axis), clip.file);

  // file axes -> world axes: rows are forward, left = up x forward, up
  const std::vector<Eigen::Isometry3d> rest = clip.global_poses(-1);
  const Eigen::Vector3d up = Eigen::Vector3d::Unit(map.up_axis);
  Eigen::Vector3d forward = Eigen::Vector3d::UnitZ();
  if (map.up_axis == 2) forward = -Eigen::Vector3d::UnitY();
  if (map.forward) {
    forward = *map.forward;
  } else {
    const int lhip = bvh_joint("lhip");
    const int rhip = bvh_joint("rhip");
    if (lhip >= 0 && rhip >= 0) {
      Eigen::Vector3d left = rest[static_cast<size_t>(lhip)].translation() -
                             rest[static_cast<size_t>(rhip)].translation();
      left -= up * up.dot(left);
      if (left.norm() > 1e-9) forward = left.cross(up).normalized();
    }
  }
  Eigen::Matrix3d to_world;
  to_world.row(0) = forward.transpose();
  to_world.row(1) = up.cross(forward).transpose();
  to_world.row(2) = up.transpose();

  // humanoid rest pose
  const auto model = load_humanoid(humanoid);
  const mjModel* m = model.get();
  std::unique_ptr<mjData, DataDeleter> data(mj_makeData(m));
  mjData* d = data.get();
  mj_kinematics(m, d);
  const auto xpos = [&](int b) { return Eigen::Vector3d(d->xpos + 3 * b); };

  // rig bodies in model order (parents first); welded bodies follow their parent
  std::vector<RigBody> rig(static_cast<size_t>(m->nbody));
  std::vector<std::string> group_name(static_cast<size_t>(m->nbody));
  for (int b = 1; b < m->nbody; ++b) {
    RigBody& r = rig[static_cast<size_t>(b)];
    r.parent = m->body_parentid[b];
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j) {
      if (m->jnt_type[j] == mjJNT_FREE) {
        r.root = true;
        group_name[static_cast<size_t>(b)] = "root";
      } else if (m->jnt_type[j] == mjJNT_HINGE) {
        r.hinges.push_back(j);
        r.axes.push_back(Eigen::Vector3d(d->xaxis + 3 * j).normalized());
        group_name[static_cast<size_t>(b)] = group_of(mj_id2name(m, mjOBJ_JOINT, j));
      } else {
        throw std::invalid_argument("retarget_bvh: humanoid has a ball or slide joint");
      }
    }
    if (r.hinges.size() > 3) throw std::invalid_argument("retarget_bvh: more than 3 hinges");
    if (!group_name[static_cast<size_t>(b)].empty()) {
      r.bvh = bvh_joint(group_name[static_cast<size_t>(b)]);
    }
  }

  // per mapped body: rest directions of the humanoid segment and the BVH bone, and the alignment
  for (int b = 1; b < m->nbody; ++b) {
    RigBody& r = rig[static_cast<size_t>(b)];
    if (r.bvh < 0 || r.root) continue;
    const Eigen::Vector3d origin = rest[static_cast<size_t>(r.bvh)].translation();
    Eigen::Vector3d bone = Eigen::Vector3d::Zero();
    Eigen::Vector3d segment = Eigen::Vector3d::Zero();
    // a child body driven by a descendant of this BVH joint fixes both directions
    for (int c = b + 1; c < m->nbody && bone.isZero(); ++c) {
      const RigBody& child = rig[static_cast<size_t>(c)];
      if (child.parent == b && child.bvh >= 0 && is_descendant(clip, child.bvh, r.bvh)) {
        bone = to_world * (rest[static_cast<size_t>(child.bvh)].translation() - origin);
        segment = xpos(c) - xpos(b);
      }
    }
    // otherwise the first child bone, matched to the closest child body or site
    if (bone.isZero()) {
      for (size_t j = 0; j < clip.joints.size() && bone.isZero(); ++j) {
        if (clip.joints[j].parent == r.bvh) bone = to_world * clip.joints[j].offset;
      }
      if (bone.norm() < 1e-12) continue;
      double best = -2.0;
      const auto consider = [&](const Eigen::Vector3d& v) {
        if (v.norm() < 0.02) return;
        const double c = v.normalized().dot(bone.normalized());
        if (c > best) {
          best = c;
          segment = v;
        }
      };
      for (int c = b + 1; c < m->nbody; ++c) {
        if (m->body_parentid[c] == b) consider(xpos(c) - xpos(b));
      }
      for (int s = 0; s < m->nsite; ++s) {
        if (m->site_bodyid[s] == b) consider(Eigen::Vector3d(d->site_xpos + 3 * s) - xpos(b));
      }
      if (segment.isZero()) segment = bone;
    }
    if (bone.norm() < 1e-12 || segment.norm() < 1e-12) continue;
    r.rest_dir = segment.normalized();
    r.align = Eigen::Quaterniond::FromTwoVectors(r.rest_dir, bone.normalized()).toRotationMatrix();
  }

  // sole sites: the heel and toe sites, or every site when the body has none
  std::vector<int> soles;
  for (int s = 0; s < m->nsite; ++s) {
    const std::string name = mj_id2name(m, mjOBJ_SITE, s) ? mj_id2name(m, mjOBJ_SITE, s) : "";
    const bool heel = name.size() >= 4 && name.compare(name.size() - 4, 4, "heel") == 0;
    const bool toe = name.size() >= 3 && name.compare(name.size() - 3, 3, "toe") == 0;
    if (heel || toe) soles.push_back(s);
  }
  if (soles.empty()) {
    for (int s = 0; s < m->nsite; ++s) soles.push_back(s);
  }

  // root translation scale: humanoid hip height over BVH hip height, both above the soles
  double sole = std::numeric_limits<double>::infinity();
  for (const int s : soles) sole = std::min(sole, d->site_xpos[3 * s + 2]);
  double lowest = std::numeric_limits<double>::infinity();
  for (const Eigen::Isometry3d& p : rest) lowest = std::min(lowest, p.translation()[map.up_axis]);
  int hip_body = -1;
  for (int b = 1; b < m->nbody; ++b) {
    if (group_name[static_cast<size_t>(b)] == "lhip") hip_body = b;
  }
  const int root_body = [&] {
    for (int b = 1; b < m->nbody; ++b) {
      if (rig[static_cast<size_t>(b)].root) return b;
    }
    throw std::invalid_argument("retarget_bvh: humanoid has no free root joint");
  }();
  const RigBody& root = rig[static_cast<size_t>(root_body)];
  const bool use_hip = hip_body > 0 && rig[static_cast<size_t>(hip_body)].bvh >= 0;
  const int scale_joint = use_hip ? rig[static_cast<size_t>(hip_body)].bvh : root.bvh;
  const int scale_body = use_hip ? hip_body : root_body;
  const double bvh_leg = rest[static_cast<size_t>(scale_joint)].translation()[map.up_axis] - lowest;
  const double humanoid_leg = xpos(scale_body).z() - (std::isfinite(sole) ? sole : 0.0);
  if (!(bvh_leg > 1e-9)) {
    throw BvhError(clip.file, clip.joints[static_cast<size_t>(scale_joint)].line,
                   "the hip joint is not above the lowest point of the rest pose");
  }
  const double scale = humanoid_leg / bvh_leg;

  // BVH joints on the chains of the mapped ones: only these are rotated per frame
  const size_t nj = clip.joints.size();
  const int nf = clip.num_frames();
  std::vector<char> needed(nj, 0);
  for (int b = 1; b < m->nbody; ++b) {
    for (int j = rig[static_cast<size_t>(b)].bvh; j >= 0;
         j = clip.joints[static_cast<size_t>(j)].parent) {
      needed[static_cast<size_t>(j)] = 1;
    }
  }

  const int n_out = static_cast<int>(std::floor(duration / dt_out + 1e-9)) + 1;
  std::vector<Eigen::VectorXd> out;
  out.reserve(static_cast<size_t>(n_out));
  std::vector<Eigen::Matrix3d> bvh_global(nj);
  std::vector<Eigen::Vector3d> bvh_position(nj);
  std::vector<Eigen::Matrix3d> world(static_cast<size_t>(m->nbody), Eigen::Matrix3d::Identity());
  Eigen::Matrix3d turn = Eigen::Matrix3d::Identity();
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (int k = 0; k < n_out; ++k) {
    // interpolate the clip's chains at this time
    const double pos = std::min(k * dt_out / clip.frame_time, static_cast<double>(nf - 1));
    const int f0 = std::min(static_cast<int>(std::floor(pos)), nf - 1);
    const int f1 = std::min(f0 + 1, nf - 1);
    const double s = pos - f0;
    for (size_t j = 0; j < nj; ++j) {
      if (!needed[j]) continue;
      const int jj = static_cast<int>(j);
      const Eigen::Quaterniond q =
          clip.local_rotation(f0, jj).slerp(s, clip.local_rotation(f1, jj));
      const Eigen::Vector3d t =
          (1 - s) * clip.local_translation(f0, jj) + s * clip.local_translation(f1, jj);
      const int p = clip.joints[j].parent;
      if (p < 0) {
        bvh_global[j] = q.toRotationMatrix();
        bvh_position[j] = t;
      } else {
        const size_t pp = static_cast<size_t>(p);
        bvh_global[j] = bvh_global[pp] * q;
        bvh_position[j] = bvh_position[pp] + bvh_global[pp] * t;
      }
    }
    const Eigen::Vector3d root_file = bvh_position[static_cast<size_t>(root.bvh)];

    // heading: the root's initial forward turned to +x, its initial position to x = y = 0
    if (k == 0) {
      const Eigen::Vector3d heading = to_world * bvh_global[static_cast<size_t>(root.bvh)] *
                                      to_world.transpose() * Eigen::Vector3d::UnitX();
      const double yaw = std::hypot(heading.x(), heading.y()) > 1e-9
                             ? std::atan2(heading.y(), heading.x())
                             : 0.0;
      turn = axis_rotation(Eigen::Vector3d::UnitZ(), -yaw);
      start = turn * to_world * root_file * scale;
    }

    // each body's rotation from its rest pose, in tree order, from the achieved parent rotation
    Eigen::VectorXd qpos = Eigen::VectorXd::Zero(m->nq);
    for (int b = 1; b < m->nbody; ++b) {
      const RigBody& r = rig[static_cast<size_t>(b)];
      const Eigen::Matrix3d parent = world[static_cast<size_t>(r.parent)];
      if (r.bvh < 0 && !r.root) {
        world[static_cast<size_t>(b)] = parent;
        continue;
      }
      const Eigen::Matrix3d target = turn * to_world * bvh_global[static_cast<size_t>(r.bvh)] *
                                     to_world.transpose() * r.align;
      if (r.root) {
        world[static_cast<size_t>(b)] = target;
        continue;
      }
      const std::vector<double> angles = decompose(parent.transpose() * target, r);
      Eigen::Matrix3d achieved = parent;
      for (size_t i = 0; i < r.hinges.size(); ++i) {
        const int j = r.hinges[i];
        double a = angles[i];
        if (m->jnt_limited[j]) a = std::clamp(a, m->jnt_range[2 * j], m->jnt_range[2 * j + 1]);
        qpos[m->jnt_qposadr[j]] = a;
        achieved = achieved * axis_rotation(r.axes[i], a);
      }
      world[static_cast<size_t>(b)] = achieved;
    }
    const Eigen::Vector3d root_pos = turn * to_world * root_file * scale - start;
    const Eigen::Quaterniond root_q(world[static_cast<size_t>(root_body)]);
    const int adr = m->jnt_qposadr[m->body_jntadr[root_body]];
    qpos.segment<3>(adr) = root_pos;
    qpos[adr + 3] = root_q.w();
    qpos.segment<3>(adr + 4) = root_q.vec();
    out.push_back(std::move(qpos));
  }

  // feet: the lowest sole point of the whole motion at z = 0
  double min_z = std::numeric_limits<double>::infinity();
  for (const Eigen::VectorXd& q : out) {
    std::copy(q.data(), q.data() + m->nq, d->qpos);
    mj_kinematics(m, d);
    for (const int s : soles) min_z = std::min(min_z, d->site_xpos[3 * s + 2]);
  }
  if (std::isfinite(min_z)) {
    const int adr = m->jnt_qposadr[m->body_jntadr[root_body]];
    for (Eigen::VectorXd& q : out) q[adr + 2] -= min_z;
  }
  return out;
}

}  // namespace forcecap
