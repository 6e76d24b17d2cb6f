// BVH parsing and joint maps (the retargeting is in sim/bvh_retarget.cc; method: docs/bvh.md).
#include "sim/bvh.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string_view>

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

BvhClip clip_from(const BvhClip& clip, double start_s) {
  if (!(start_s >= 0)) throw std::invalid_argument("clip_from: the start must be >= 0");
  if (start_s == 0) return clip;
  const long first = std::lround(start_s / clip.frame_time);
  if (first > clip.num_frames() - 2) {
    std::ostringstream os;
    os << "the start " << start_s << " s leaves fewer than two frames of the " << clip.num_frames() << "-frame clip";
    throw std::invalid_argument(os.str());
  }
  BvhClip out = clip;
  out.frames = clip.frames.bottomRows(clip.num_frames() - first);
  out.start_s = clip.start_s + static_cast<double>(first) * clip.frame_time;
  return out;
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
    case BvhUnits::kMillimetres:
      return 0.001;
    case BvhUnits::kInches:
      return 0.0254;
  }
  return 1.0;
}

const char* units_name(BvhUnits units) {
  switch (units) {
    case BvhUnits::kMetres:
      return "m";
    case BvhUnits::kCentimetres:
      return "cm";
    case BvhUnits::kMillimetres:
      return "mm";
    case BvhUnits::kInches:
      return "in";
  }
  return "m";
}

BvhUnits detect_units(double rest_height, const std::string& file) {
  if (rest_height >= 0.5 && rest_height < 3.0) return BvhUnits::kMetres;
  if (rest_height >= 3.0 && rest_height < 100.0) return BvhUnits::kInches;
  if (rest_height >= 100.0 && rest_height <= 300.0) return BvhUnits::kCentimetres;
  if (rest_height >= 500.0 && rest_height <= 3000.0) return BvhUnits::kMillimetres;
  throw BvhError(file, 0, "cannot tell the units of a skeleton " + std::to_string(rest_height) +
                              " units tall at its reference pose; give 'units:' in the joint "
                              "map, or a 'reference:' pose in which the actor stands");
}

std::string BvhReference::describe() const {
  return rest ? std::string("rest") : "frame " + std::to_string(frame);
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
  std::map<std::string, int> option_lines;  // option key -> the line that gave it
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

    // options "key: value" (each at most once), else "humanoid_joint bvh_joint"
    if (!tokens.empty() && tokens[0].back() == ':') {
      const auto [it, fresh] = option_lines.emplace(std::string(tokens[0]), n);
      if (!fresh) fail("'" + it->first + "' given twice (first at line " + std::to_string(it->second) + ")");
    }
    if (!tokens.empty() && tokens[0] == "reference:") {
      long long frame = 0;
      if (tokens.size() == 2 && tokens[1] == "rest") {
        map.reference.rest = true;
      } else if (tokens.size() == 3 && tokens[1] == "frame" && parse_int(tokens[2], &frame) &&
                 frame >= 0 && frame <= std::numeric_limits<int>::max()) {
        map.reference.rest = false;
        map.reference.frame = static_cast<int>(frame);
      } else {
        fail("expected 'reference: frame N' (N >= 0) or 'reference: rest'");
      }
      map.reference.line = n;
    } else if (!tokens.empty() && tokens[0].back() == ':') {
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
        map.forward_line = n;
      } else if (key == "units:") {
        if (value == "m") {
          map.units = BvhUnits::kMetres;
        } else if (value == "cm") {
          map.units = BvhUnits::kCentimetres;
        } else if (value == "mm") {
          map.units = BvhUnits::kMillimetres;
        } else if (value == "in") {
          map.units = BvhUnits::kInches;
        } else if (value == "auto") {
          map.units.reset();
        } else {
          fail("units must be m, cm, mm, in or auto, found '" + show(value) + "'");
        }
        map.units_line = n;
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

}  // namespace forcecap
