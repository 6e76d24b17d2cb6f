// The humanoid generator: de Leva's 1996 segment table scaled to a subject, written as MJCF.
//
// Scaling: every segment length is its de Leva fraction of stature times the height; every mass is
// its de Leva percentage, normalized so the 16 segments sum to exactly 100 %, times the mass. The
// vertical chain head + trunk + thigh + shank is shorter than the stature; the rest is the ankle
// height (ankle joint centre above the sole), so the standing height is exact by construction.
// Dimensions de Leva does not give are fractions of height: hip joint centres 0.05 H either side
// of the pelvis origin, shoulder joint centres 0.10 H either side and 0.025 H below C7, foot width
// 0.38 of foot length, ankle at 0.25 of the foot length in front of the heel. All joint centres lie
// in the frontal plane x = 0 at qpos zero.
//
// A varied body (make_humanoid with a HumanoidVariation, the simulator's person): each segment
// type's length, mass share and COM fraction are changed first (length and mass by factors, the COM
// by a shift), the hip and shoulder spacings by factors; then every length (segments, spacings,
// shoulder drop, ankle height, which scales with the foot) is multiplied by one factor so the
// standing height is still the subject's height, and the masses are normalized over the varied
// shares so they still sum to the subject's mass. Factors of 1 and shifts of 0 give the nominal
// numbers, but make_humanoid(subject) skips the stature factor so it stays bit-identical.
//
// Body frames (all aligned with the world at qpos zero) and segment end points:
//   pelvis   origin at MIDH (mid hip joint centres); lower trunk MIDH..OMPH upward
//   abdomen  origin at OMPH; middle trunk OMPH..XYPH upward
//   thorax   origin at XYPH; upper trunk XYPH..CERV upward
//   head     origin at CERV (neck joint); head+neck CERV..VERT upward
//   limbs    origin at the proximal joint centre, segment downward along -z
//   foot     origin at the ankle joint centre, heel-to-toe along +x, sole at z = -ankle height
// de Leva measures the trunk and head COM from the upper end point and the foot COM from the heel.
// Principal inertia (x, y, z) = m (r L)^2 with r = (sagittal, transverse, longitudinal) radii of
// upright segments and (longitudinal, transverse, sagittal) for the foot.
//
// Joint signs follow the right-hand rule about world x (forward), y (left), z (up). Limits, degrees
// (left side; the right side mirrors x and z):
//   lumbar_x -25..25, lumbar_y -25..50 (+ flexion), lumbar_z -20..20
//   thoracic_x -20..20, thoracic_y -20..40 (+ flexion), thoracic_z -30..30
//   neck_x -40..40, neck_y -50..60 (+ flexion), neck_z -70..70
//   lshoulder_x -30..170 (+ abduction), lshoulder_y -170..60 (- flexion), lshoulder_z -70..90
//   (+ external rotation); lelbow -150..5 (- flexion)
//   lhip_x -30..45 (+ abduction), lhip_y -120..30 (- flexion), lhip_z -45..50 (+ external; the
//   hip rotation also stands in for the knee's axial rotation and the subtalar joint, which the
//   model lacks: a pelvis turned 40 degrees over planted feet while bending 30 forward needs
//   -44/+48, docs/rig.md)
//   lknee -5..150 (+ flexion); lankle_x -40..20 (+ eversion), lankle_y -40..50 (+ plantarflexion).
//   The ankle's dorsiflexion and inversion are the weight-bearing ranges, not the passive clinical
//   ones (20 and 35 degrees): a loaded ankle in a squat or lunge reaches about 40 degrees of
//   dorsiflexion (the weight-bearing lunge test of Bennell et al., 1998), and the foot's inversion
//   includes the midfoot, which the model lacks. A body 5 % off de Leva's proportions needs them in
//   the squats and the sideways step (docs/rig.md, "Body variation").
// Maximum torques, N m, for a 70 kg 1.75 m subject, scaled by mass * height (hip about 2.9 N m per
// kg, knee about 2.6): lumbar 150/200/100 (x/y/z), thoracic 120/150/80, neck 30/40/20, shoulder
// 80/90/50, elbow 70, hip 150/200/80, knee 180, ankle 60/150.
// Every hinge carries armature (0.02 kg m^2 trunk and legs, 0.01 arms and neck) and damping
// (1.0 and 0.3 N m s/rad) for a stable simulation at 1-2 ms.
//
// Sites: the Move sphere and the Wiimote sit at the palm centre (half the hand length from the
// wrist). The IMU site frame is the Wiimote device frame as held: x distal along the hand (world
// -z at qpos zero), y toward the thumb (world +x, forward, at qpos zero), z = x cross y (world -y),
// the same for both hands. kin_<name> sites: head at the head centre (0.55 of C7-to-vertex above
// C7), neck at C7, torso at the middle of the trunk (half of C7-to-MIDH), shoulders, elbows, hips,
// knees at the joint centres, hands at the palm centre, feet at the ankle joint centre.
#include "recon/body/humanoid.h"

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <initializer_list>
#include <iomanip>
#include <map>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "recon/contract/data_paths.h"

namespace forcecap {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMaleStature = 1741.0;    // mm, de Leva's reference subject
constexpr double kFemaleStature = 1735.0;  // mm
constexpr double kReferenceMassHeight = 70.0 * 1.75;  // kg m, for the torque table

constexpr std::array<const char*, 10> kSegmentNames = {
    "head", "upper_trunk", "middle_trunk", "lower_trunk", "upper_arm",
    "forearm", "hand", "thigh", "shank", "foot"};

// One de Leva row, percentages turned into fractions.
struct TableRow {
  double mass_pct = 0;
  double length_frac = 0;
  double com_frac = 0;
  double r_sagittal = 0;
  double r_transverse = 0;
  double r_longitudinal = 0;
};
using Table = std::map<std::string, TableRow>;

[[noreturn]] void table_error(const std::string& file, int line, const std::string& reason) {
  throw std::runtime_error(file + ":" + std::to_string(line) + ": " + reason);
}

double parse_number(const std::string& text, const std::string& file, int line,
                    const char* column) {
  const char* begin = text.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  if (text.empty() || end != begin + text.size() || !std::isfinite(value)) {
    table_error(file, line, std::string("column ") + column + ": not a number: '" + text + "'");
  }
  return value;
}

// reads the table of one sex, checking every row of both
Table read_table(Sex sex) {
  const std::string file = model_path("anthropometry/deleva1996.csv").string();
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file + ": cannot open the de Leva table");
  static const char* kHeader =
      "sex,segment,proximal,distal,mass_pct,length_mm,length_frac,com_pct,r_sagittal_pct,"
      "r_transverse_pct,r_longitudinal_pct";
  static const std::array<const char*, 7> kNumericColumns = {
      "mass_pct", "length_mm", "length_frac", "com_pct", "r_sagittal_pct", "r_transverse_pct",
      "r_longitudinal_pct"};
  std::map<std::string, Table> tables;
  std::string text;
  int line = 0;
  bool header_seen = false;
  while (std::getline(in, text)) {
    ++line;
    if (!text.empty() && text.back() == '\r') text.pop_back();
    if (text.empty() || text[0] == '#') continue;
    if (!header_seen) {
      if (text != kHeader) table_error(file, line, "expected the header row '" + std::string(kHeader) + "'");
      header_seen = true;
      continue;
    }
    // split the row into its eleven fields
    std::vector<std::string> fields;
    std::stringstream row(text);
    for (std::string field; std::getline(row, field, ',');) fields.push_back(field);
    if (!text.empty() && text.back() == ',') fields.emplace_back();
    if (fields.size() != 11) {
      table_error(file, line, "expected 11 fields, found " + std::to_string(fields.size()));
    }
    if (fields[0] != "male" && fields[0] != "female") {
      table_error(file, line, "sex must be male or female, not '" + fields[0] + "'");
    }
    bool known = false;
    for (const char* name : kSegmentNames) known = known || fields[1] == name;
    if (!known) table_error(file, line, "unknown segment '" + fields[1] + "'");
    std::array<double, 7> v{};
    for (int i = 0; i < 7; ++i) v[i] = parse_number(fields[4 + i], file, line, kNumericColumns[i]);
    for (int i = 0; i < 7; ++i) {
      if (!(v[i] > 0)) table_error(file, line, std::string(kNumericColumns[i]) + " must be positive");
    }
    if (v[0] > 100 || v[3] > 100) table_error(file, line, "a percentage exceeds 100");
    const double stature = fields[0] == "male" ? kMaleStature : kFemaleStature;
    if (std::abs(v[2] - v[1] / stature) > 1e-4) {
      table_error(file, line, "length_frac disagrees with length_mm / stature");
    }
    Table& table = tables[fields[0]];
    if (table.count(fields[1]) != 0) table_error(file, line, "duplicate segment '" + fields[1] + "'");
    table[fields[1]] = {v[0], v[2], v[3] / 100, v[4] / 100, v[5] / 100, v[6] / 100};
  }
  if (!header_seen) table_error(file, line, "no header row");
  const std::string wanted = sex == Sex::kMale ? "male" : "female";
  const Table& table = tables[wanted];
  for (const char* name : kSegmentNames) {
    if (table.count(name) == 0) {
      table_error(file, line, "missing segment '" + std::string(name) + "' for " + wanted);
    }
  }
  return table;
}

// number formatting for MJCF attributes
std::string num(double x) {
  std::ostringstream s;
  s << std::setprecision(12) << x;
  return s.str();
}
std::string vec(double x, double y, double z) { return num(x) + " " + num(y) + " " + num(z); }
std::string vec(const Eigen::Vector3d& v) { return vec(v.x(), v.y(), v.z()); }

// a joint as listed in the limits table: left-side limits, reference torque, armature, damping
struct JointSpec {
  const char* suffix;  // axis suffix or empty for a single hinge
  char axis;           // 'x', 'y' or 'z'
  double lower_deg;
  double upper_deg;
  double torque;
};

struct Builder {
  const Subject& subject;
  Humanoid& out;
  std::ostringstream xml;
  int depth = 0;

  std::string pad() const { return std::string(2 * static_cast<std::size_t>(depth), ' '); }

  void open_body(const std::string& name, const Eigen::Vector3d& pos) {
    xml << pad() << "<body name=\"" << name << "\" pos=\"" << vec(pos) << "\">\n";
    ++depth;
  }
  void close_body() {
    --depth;
    xml << pad() << "</body>\n";
  }

  // explicit inertial from de Leva, recorded as a Segment
  void inertial(const std::string& body, double mass, double length, const Eigen::Vector3d& com,
                const Eigen::Vector3d& radii) {
    const Eigen::Vector3d inertia = mass * (radii * length).array().square().matrix();
    xml << pad() << "<inertial pos=\"" << vec(com) << "\" mass=\"" << num(mass)
        << "\" diaginertia=\"" << vec(inertia) << "\"/>\n";
    out.segments.push_back({body, mass, length, com, inertia});
  }

  // hinges of one body; side is +1 for left or unpaired, -1 for right (mirrors x and z limits)
  void hinges(const std::string& prefix, const std::string& body, std::initializer_list<JointSpec> specs,
              double side, double armature, double damping) {
    const double torque_scale = subject.mass * subject.height / kReferenceMassHeight;
    for (const JointSpec& spec : specs) {
      double lower = spec.lower_deg * kDeg;
      double upper = spec.upper_deg * kDeg;
      if (side < 0 && spec.axis != 'y') {
        const double l = lower;
        lower = -upper;
        upper = -l;
      }
      const std::string name = prefix + spec.suffix;
      const char* axis = spec.axis == 'x' ? "1 0 0" : spec.axis == 'y' ? "0 1 0" : "0 0 1";
      xml << pad() << "<joint name=\"" << name << "\" type=\"hinge\" pos=\"0 0 0\" axis=\"" << axis
          << "\" limited=\"true\" range=\"" << num(lower) << " " << num(upper)
          << "\" armature=\"" << num(armature) << "\" damping=\"" << num(damping) << "\"/>\n";
      out.joints.push_back({name, body, lower, upper, spec.torque * torque_scale});
    }
  }

  void capsule(const std::string& name, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
               double radius) {
    xml << pad() << "<geom name=\"" << name << "\" type=\"capsule\" fromto=\"" << vec(a) << " "
        << vec(b) << "\" size=\"" << num(radius)
        << "\" mass=\"0\" contype=\"0\" conaffinity=\"0\" rgba=\"0.8 0.6 0.45 1\"/>\n";
  }
  void sphere(const std::string& name, const Eigen::Vector3d& pos, double radius) {
    xml << pad() << "<geom name=\"" << name << "\" type=\"sphere\" pos=\"" << vec(pos)
        << "\" size=\"" << num(radius)
        << "\" mass=\"0\" contype=\"0\" conaffinity=\"0\" rgba=\"0.8 0.6 0.45 1\"/>\n";
  }
  void site(const std::string& name, const Eigen::Vector3d& pos, const char* extra = "") {
    xml << pad() << "<site name=\"" << name << "\" pos=\"" << vec(pos) << "\" size=\"0.01\"" << extra
        << "/>\n";
  }
};

// segment mass, length, radii and COM fraction of one subject from the de Leva table, changed by
// a variation when there is one (factors of 1 and shifts of 0 leave every value bit-identical)
struct Segments {
  const Table& table;
  double pct_sum;  // mass normalization over the 16 segments
  double h;        // subject height, m
  double mass_kg;
  const HumanoidVariation* var = nullptr;  // null: de Leva's averages
  double scale = 1;                        // the stature rescale of a varied body

  const SegmentVariation& v(const char* s) const {
    static const SegmentVariation kNone;
    if (var == nullptr) return kNone;
    for (int i = 0; i < kNumSegmentTypes; ++i) {
      if (std::string(kSegmentNames[i]) == s) return var->segment[i];
    }
    throw std::logic_error(std::string("unknown segment type ") + s);
  }
  double mass(const char* s) const { return table.at(s).mass_pct * v(s).mass / pct_sum * mass_kg; }
  double length(const char* s) const { return table.at(s).length_frac * h * v(s).length * scale; }
  Eigen::Vector3d radii(const char* s, bool foot) const {
    const TableRow& r = table.at(s);
    return foot ? Eigen::Vector3d(r.r_longitudinal, r.r_transverse, r.r_sagittal)
                : Eigen::Vector3d(r.r_sagittal, r.r_transverse, r.r_longitudinal);
  }
  double com_frac(const char* s) const { return table.at(s).com_frac + v(s).com_shift; }
  double hip_width() const { return (var ? var->hip_width : 1.0) * scale; }
  double shoulder_width() const { return (var ? var->shoulder_width : 1.0) * scale; }
};

// the segments of the standing chain, sole (ankle height) excluded
constexpr std::array<const char*, 6> kVerticalChain = {"head", "upper_trunk", "middle_trunk",
                                                        "lower_trunk", "thigh", "shank"};

// the factor that brings a varied body's stature back to the subject's height: the varied chain
// plus the ankle height, which scales with the foot
double stature_scale(const Segments& seg) {
  double nominal = 0, varied = 0;
  for (const char* s : kVerticalChain) {
    nominal += seg.table.at(s).length_frac * seg.h;
    varied += seg.table.at(s).length_frac * seg.h * seg.v(s).length;
  }
  const double ankle = seg.h - nominal;
  return seg.h / (varied + ankle * seg.v("foot").length);
}

void check_variation(const HumanoidVariation& var, const Table& table) {
  auto factor = [](double f, const std::string& what) {
    if (!(f >= 0.5 && f <= 1.5)) {
      throw std::invalid_argument("body variation: " + what + " factor " + num(f) +
                                  " is outside 0.5..1.5");
    }
  };
  for (int i = 0; i < kNumSegmentTypes; ++i) {
    const std::string name = kSegmentNames[i];
    factor(var.segment[i].length, name + " length");
    factor(var.segment[i].mass, name + " mass");
    const double com = table.at(name).com_frac + var.segment[i].com_shift;
    if (!(com >= 0.05 && com <= 0.95)) {
      throw std::invalid_argument("body variation: " + name + " COM shift " +
                                  num(var.segment[i].com_shift) + " leaves the COM outside its segment");
    }
  }
  factor(var.hip_width, "hip width");
  factor(var.shoulder_width, "shoulder width");
}

// the lengths and widths the skeleton is built from, m
struct Dimensions {
  double l_head, l_upper, l_middle, l_lower, l_thigh, l_shank, l_foot;
  double ankle_height, hip_half_width, shoulder_half_width, shoulder_drop, foot_width, heel_back;
};

Dimensions dimensions(const Segments& seg) {
  const double h = seg.h;
  Dimensions d{};
  d.l_head = seg.length("head");
  d.l_upper = seg.length("upper_trunk");
  d.l_middle = seg.length("middle_trunk");
  d.l_lower = seg.length("lower_trunk");
  d.l_thigh = seg.length("thigh");
  d.l_shank = seg.length("shank");
  d.l_foot = seg.length("foot");
  d.ankle_height = h - (d.l_head + d.l_upper + d.l_middle + d.l_lower + d.l_thigh + d.l_shank);
  if (!(d.ankle_height > 0.02 * h)) {
    throw std::runtime_error("de Leva table leaves no room for the foot below the ankle");
  }
  d.hip_half_width = 0.05 * h * seg.hip_width();
  d.shoulder_half_width = 0.10 * h * seg.shoulder_width();
  d.shoulder_drop = 0.025 * h * seg.scale;
  d.foot_width = 0.38 * d.l_foot;
  d.heel_back = 0.25 * d.l_foot;
  return d;
}

// a segment hanging from the body just opened: inertia from de Leva's row `segment` (its COM that
// fraction of the length below the joint) and a capsule down its length
void hanging_segment(Builder& b, const Segments& seg, const std::string& name, const char* segment,
                     double length, double radius) {
  using V = Eigen::Vector3d;
  b.inertial(name, seg.mass(segment), length, V(0, 0, -length * seg.com_frac(segment)),
             seg.radii(segment, false));
  b.capsule(name + "_geom", V(0, 0, 0), V(0, 0, -length), radius);
}

// one arm on the thorax: side +1 left, -1 right
void add_arm(Builder& b, const Segments& seg, const Dimensions& d, double side) {
  using V = Eigen::Vector3d;
  const double h = seg.h;
  const std::string s = side > 0 ? "l" : "r";
  const double l_arm = seg.length("upper_arm");
  const double l_fore = seg.length("forearm");
  const double l_hand = seg.length("hand");
  b.open_body(s + "upperarm", V(0, side * d.shoulder_half_width, d.l_upper - d.shoulder_drop));
  b.hinges(s + "shoulder", s + "upperarm", {{"_x", 'x', -30, 170, 80}, {"_y", 'y', -170, 60, 90},
                                            {"_z", 'z', -70, 90, 50}}, side, 0.01, 0.3);
  hanging_segment(b, seg, s + "upperarm", "upper_arm", l_arm, 0.025 * h);

  b.open_body(s + "forearm", V(0, 0, -l_arm));
  b.hinges(s + "elbow", s + "forearm", {{"", 'y', -150, 5, 70}}, side, 0.01, 0.3);
  hanging_segment(b, seg, s + "forearm", "forearm", l_fore, 0.02 * h);
  b.site("kin_" + s + "elbow", V(0, 0, 0));

  b.open_body(s + "hand", V(0, 0, -l_fore));
  hanging_segment(b, seg, s + "hand", "hand", l_hand, 0.015 * h);
  const V palm(0, 0, -0.5 * l_hand);
  b.site(s + "hand_move", palm);
  b.site(s + "hand_imu", palm, " xyaxes=\"0 0 -1 1 0 0\"");
  b.site("kin_" + s + "hand", palm);
  b.close_body();
  b.close_body();
  b.close_body();
}

// one leg on the pelvis: side +1 left, -1 right
void add_leg(Builder& b, const Segments& seg, const Dimensions& d, double side) {
  using V = Eigen::Vector3d;
  const double h = seg.h;
  const double l_thigh = d.l_thigh;
  const double l_shank = d.l_shank;
  const double l_foot = d.l_foot;
  const double ankle_height = d.ankle_height;
  const double hip_half_width = d.hip_half_width;
  const double foot_width = d.foot_width;
  const double heel_back = d.heel_back;
  const std::string s = side > 0 ? "l" : "r";
  b.open_body(s + "thigh", V(0, side * hip_half_width, 0));
  b.hinges(s + "hip", s + "thigh", {{"_x", 'x', -30, 45, 150}, {"_y", 'y', -120, 30, 200},
                                    {"_z", 'z', -45, 50, 80}}, side, 0.02, 1.0);
  hanging_segment(b, seg, s + "thigh", "thigh", l_thigh, 0.035 * h);
  b.site("kin_" + s + "hip", V(0, 0, 0));

  b.open_body(s + "shank", V(0, 0, -l_thigh));
  b.hinges(s + "knee", s + "shank", {{"", 'y', -5, 150, 180}}, side, 0.02, 1.0);
  hanging_segment(b, seg, s + "shank", "shank", l_shank, 0.028 * h);
  b.site("kin_" + s + "knee", V(0, 0, 0));

  b.open_body(s + "foot", V(0, 0, -l_shank));
  b.hinges(s + "ankle", s + "foot", {{"_x", 'x', -40, 20, 60}, {"_y", 'y', -40, 50, 150}}, side,
           0.02, 1.0);
  b.inertial(s + "foot", seg.mass("foot"), l_foot,
             V(l_foot * seg.com_frac("foot") - heel_back, 0, -0.5 * ankle_height), seg.radii("foot", true));
  b.xml << b.pad() << "<geom name=\"" << s << "foot_geom\" type=\"box\" pos=\""
        << vec(0.5 * l_foot - heel_back, 0, -0.5 * ankle_height) << "\" size=\""
        << vec(0.5 * l_foot, 0.5 * foot_width, 0.5 * ankle_height)
        << "\" mass=\"0\" contype=\"1\" conaffinity=\"1\" rgba=\"0.3 0.3 0.35 1\"/>\n";
  b.site("kin_" + s + "foot", V(0, 0, 0));
  b.site(s + "heel", V(-heel_back, 0, -ankle_height));
  b.site(s + "toe", V(l_foot - heel_back, 0, -ankle_height));
  b.site(s + "foot", V(0.5 * l_foot - heel_back, 0, -ankle_height));
  b.close_body();
  b.close_body();
  b.close_body();
}

}  // namespace

const std::array<const char*, kNumSegmentTypes>& segment_type_names() { return kSegmentNames; }

namespace {

Humanoid build_humanoid(const Subject& subject, const HumanoidVariation* var) {
  if (!(subject.height >= 1.2 && subject.height <= 2.2)) {
    throw std::invalid_argument("subject height " + num(subject.height) +
                                " m is outside 1.2..2.2 m");
  }
  if (!(subject.mass >= 30.0 && subject.mass <= 150.0)) {
    throw std::invalid_argument("subject mass " + num(subject.mass) + " kg is outside 30..150 kg");
  }
  const Table table = read_table(subject.sex);
  const double h = subject.height;

  // mass normalization over the 16 segments (bilateral segments count twice)
  if (var != nullptr) check_variation(*var, table);
  Segments seg{table, 0.0, h, subject.mass, var, 1.0};
  for (const auto& [name, row] : table) {
    const bool bilateral = name != "head" && name.find("trunk") == std::string::npos;
    seg.pct_sum += (bilateral ? 2.0 : 1.0) * row.mass_pct * seg.v(name.c_str()).mass;
  }
  if (var != nullptr) seg.scale = stature_scale(seg);
  auto mass = [&](const char* s) { return seg.mass(s); };
  auto radii = [&](const char* s, bool foot) { return seg.radii(s, foot); };
  auto com_frac = [&](const char* s) { return seg.com_frac(s); };
  const Dimensions d = dimensions(seg);
  const double l_head = d.l_head;
  const double l_upper = d.l_upper;
  const double l_middle = d.l_middle;
  const double l_lower = d.l_lower;
  const double hip_half_width = d.hip_half_width;
  const double shoulder_half_width = d.shoulder_half_width;
  const double shoulder_drop = d.shoulder_drop;

  Humanoid out;
  out.subject = subject;
  out.standing_root_height = d.ankle_height + d.l_shank + d.l_thigh;
  out.foot_length = d.l_foot;
  out.foot_width = d.foot_width;
  out.lateral_foot_offset = hip_half_width;
  Builder b{subject, out, {}, 0};
  using V = Eigen::Vector3d;

  // pelvis: lower trunk, COM measured down from OMPH
  b.open_body("pelvis", V(0, 0, out.standing_root_height));
  b.xml << b.pad() << "<freejoint name=\"root\"/>\n";
  b.inertial("pelvis", mass("lower_trunk"), l_lower, V(0, 0, l_lower * (1 - com_frac("lower_trunk"))),
             radii("lower_trunk", false));
  b.capsule("pelvis_geom", V(0, -hip_half_width, 0.4 * l_lower), V(0, hip_half_width, 0.4 * l_lower),
            0.05 * h);

  // abdomen: middle trunk
  b.open_body("abdomen", V(0, 0, l_lower));
  b.hinges("lumbar", "abdomen", {{"_x", 'x', -25, 25, 150}, {"_y", 'y', -25, 50, 200},
                                 {"_z", 'z', -20, 20, 100}}, 1, 0.02, 1.0);
  b.inertial("abdomen", mass("middle_trunk"), l_middle,
             V(0, 0, l_middle * (1 - com_frac("middle_trunk"))), radii("middle_trunk", false));
  b.capsule("abdomen_geom", V(0, -0.06 * h, 0.5 * l_middle), V(0, 0.06 * h, 0.5 * l_middle), 0.05 * h);
  const double trunk_length = l_lower + l_middle + l_upper;
  b.site("kin_torso", V(0, 0, 0.5 * trunk_length - l_lower));

  // thorax: upper trunk, with the head and both arms
  b.open_body("thorax", V(0, 0, l_middle));
  b.hinges("thoracic", "thorax", {{"_x", 'x', -20, 20, 120}, {"_y", 'y', -20, 40, 150},
                                  {"_z", 'z', -30, 30, 80}}, 1, 0.02, 1.0);
  b.inertial("thorax", mass("upper_trunk"), l_upper, V(0, 0, l_upper * (1 - com_frac("upper_trunk"))),
             radii("upper_trunk", false));
  b.capsule("thorax_geom", V(0, -0.07 * h, 0.55 * l_upper), V(0, 0.07 * h, 0.55 * l_upper), 0.06 * h);
  b.site("kin_neck", V(0, 0, l_upper));
  b.site("kin_lshoulder", V(0, shoulder_half_width, l_upper - shoulder_drop));
  b.site("kin_rshoulder", V(0, -shoulder_half_width, l_upper - shoulder_drop));

  // head: de Leva's head includes the neck, COM measured down from the vertex
  b.open_body("head", V(0, 0, l_upper));
  b.hinges("neck", "head", {{"_x", 'x', -40, 40, 30}, {"_y", 'y', -50, 60, 40},
                            {"_z", 'z', -70, 70, 20}}, 1, 0.01, 0.3);
  b.inertial("head", mass("head"), l_head, V(0, 0, l_head * (1 - com_frac("head"))),
             radii("head", false));
  b.capsule("neck_geom", V(0, 0, 0), V(0, 0, 0.3 * l_head), 0.025 * h);
  b.sphere("head_geom", V(0, 0, 0.6 * l_head), 0.4 * l_head);
  b.site("kin_head", V(0, 0, 0.55 * l_head));
  b.close_body();

  // arms, left then right
  for (const double side : {1.0, -1.0}) add_arm(b, seg, d, side);
  b.close_body();  // thorax
  b.close_body();  // abdomen

  // legs, left then right
  for (const double side : {1.0, -1.0}) add_leg(b, seg, d, side);
  b.close_body();  // pelvis
  out.body_xml = b.xml.str();
  return out;
}

}  // namespace

Humanoid make_humanoid(const Subject& subject) { return build_humanoid(subject, nullptr); }

Humanoid make_humanoid(const Subject& subject, const HumanoidVariation& variation) {
  return build_humanoid(subject, &variation);
}

std::string standalone_mjcf(const Humanoid& humanoid) {
  std::ostringstream xml;
  xml << "<mujoco model=\"forcecap_humanoid\">\n"
      << "  <compiler angle=\"radian\"/>\n"
      << "  <option timestep=\"0.001\"/>\n"
      << "  <worldbody>\n"
      << humanoid.body_xml << "  </worldbody>\n"
      << "</mujoco>\n";
  return xml.str();
}

std::vector<std::string> qpos_names(const Humanoid& humanoid) {
  std::vector<std::string> names = {"root_x",  "root_y",  "root_z", "root_qw",
                                    "root_qx", "root_qy", "root_qz"};
  for (const HumanoidJoint& joint : humanoid.joints) names.push_back("q_" + joint.name);
  return names;
}

}  // namespace forcecap
