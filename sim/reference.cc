// Reference motions: a T-pose for calibration, then the scenario's motion primitives in order,
// blended smoothly. Each primitive asks for a Pose (upper-body angles, pelvis orientation and
// height, a COM target and two foot targets with their headings); the PoseSolver
// (sim/reference_solver.cc) pins the feet and shifts the pelvis until the whole-body COM sits on
// the target. BVH clips become tracks of Poses in sim/reference_bvh.cc.
#include "sim/reference.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "recon/contract/samples.h"
#include "sim/reference_pose.h"

namespace forcecap {

Eigen::VectorXd ReferenceMotion::at(double t) const {
  if (qpos.empty()) return {};
  const double x = std::clamp(t / dt, 0.0, static_cast<double>(qpos.size() - 1));
  const std::size_t i = static_cast<std::size_t>(std::floor(x));
  if (i + 1 >= qpos.size()) return qpos.back();
  const double a = x - static_cast<double>(i);
  Eigen::VectorXd q = (1 - a) * qpos[i] + a * qpos[i + 1];
  // same-hemisphere quaternions interpolate the short way
  Eigen::Vector4d q0 = qpos[i].segment<4>(3), q1 = qpos[i + 1].segment<4>(3);
  if (q0.dot(q1) < 0) q1 = -q1;
  q.segment<4>(3) = ((1 - a) * q0 + a * q1).normalized();
  return q;
}

namespace {

using reference::blend;
using reference::BvhTrack;
using reference::kDt;
using reference::kFootTolerance;
using reference::Pose;
using reference::PoseSolver;
using reference::Stage;

constexpr double kBlendS = 0.5;        // between segments
constexpr double kFromTPoseS = 1.0;    // from the calibration T-pose to the first segment
constexpr double kDeg = M_PI / 180.0;
// step_off timing, s: weight shift onto the stance foot, pause, step, weight shared
constexpr double kShiftS = 1.3;
constexpr double kStepStartS = 1.85;
constexpr double kStepS = 1.2;
constexpr double kShareS = 1.3;
constexpr double kPauseS = 0.25;
constexpr double kSharedFraction = 0.3;  // of the way from the stance foot to the floor foot
constexpr double kStepClearance = 0.04;  // m: a stepping sole passes this far above the plate top
constexpr double kMinPlannedShare = 0.075;  // a foot with less of the weight leaves the support plan

// quintic smoothstep: 0 -> 1 with zero first and second derivatives at both ends
double smoothstep(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 + u * (-15 + 6 * u));
}

// progress of a phase that starts at t0 and lasts len
double phase(double u, double t0, double len) { return smoothstep((u - t0) / len); }

// whole cycles of a periodic primitive: the frequency that fits them into the duration
double fitted_rate(const MotionSegment& seg, double rate) {
  const double cycles = std::max(1.0, std::round(seg.duration * rate));
  return cycles / seg.duration;
}

double bump(double f, double u) { return 0.5 * (1 - std::cos(2 * M_PI * f * u)); }

int side_index(const std::string& side) { return side == "right" ? 1 : 0; }

Pose quiet_stand(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const double a = segment_param(seg, "sway_cm") / 100.0;
  // two incommensurate slow sines per axis, like natural postural sway
  p.com.x() += a * (0.7 * std::sin(2 * M_PI * 0.21 * u) + 0.3 * std::sin(2 * M_PI * 0.47 * u + 1.0));
  p.com.y() += a * (0.5 * std::sin(2 * M_PI * 0.17 * u + 2.0) + 0.2 * std::sin(2 * M_PI * 0.39 * u));
  return p;
}

Pose squat(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const double drop = segment_param(seg, "depth") * bump(fitted_rate(seg, segment_param(seg, "rate")), u);
  p.pelvis_drop += drop;
  // the trunk leans, the arms come forward and the COM moves back toward the ankles as the hips
  // sink, so the shanks stay within the ankle's dorsiflexion range
  p.pelvis_rpy.y() += 0.6 * drop;
  st.add(p, "lumbar_y", 1.6 * drop);
  st.add(p, "thoracic_y", 0.8 * drop);
  if (segment_word(seg, "arms") == "up") {
    // the arms rise overhead, elbows straight, as the hips sink
    const double depth = segment_param(seg, "depth");
    const double b = depth > 0 ? drop / depth : 0.0;
    for (const auto& [s, sign] : {std::pair{"l", 1.0}, std::pair{"r", -1.0}}) {
      st.add(p, std::string(s) + "shoulder_y", -2.5 * b);
      st.add(p, std::string(s) + "shoulder_x", sign * 0.15 * b);
      st.add(p, std::string(s) + "elbow", 0.2 * b);
    }
  } else {
    st.add(p, "lshoulder_y", -4.0 * drop);
    st.add(p, "rshoulder_y", -4.0 * drop);
  }
  p.com.x() -= 0.12 * drop;
  return p;
}

Pose lean(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  double heading = 0;
  if (auto it = seg.params.find("direction"); it != seg.params.end()) {
    heading = it->second * kDeg;
  } else {
    const std::string d = segment_word(seg, "direction");
    heading = d == "back" ? M_PI : d == "left" ? M_PI / 2 : d == "right" ? -M_PI / 2 : 0.0;
  }
  const double b = bump(fitted_rate(seg, segment_param(seg, "rate")), u);
  const double tilt = segment_param(seg, "amplitude") * kDeg * b;
  const double fwd = tilt * std::cos(heading), left = tilt * std::sin(heading);
  // forward flexion spread over pelvis, lumbar and thoracic spine; a left lean is negative x
  p.pelvis_rpy.y() += 0.3 * fwd;
  st.add(p, "lumbar_y", 0.4 * fwd);
  st.add(p, "thoracic_y", 0.3 * fwd);
  p.pelvis_rpy.x() -= 0.2 * left;
  st.add(p, "lumbar_x", -0.45 * left);
  st.add(p, "thoracic_x", -0.35 * left);
  p.com += segment_param(seg, "com_shift") * b * Eigen::Vector2d(std::cos(heading), std::sin(heading));
  return p;
}

Pose weight_shift(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const Eigen::Vector2d across = st.board_foot(0).head<2>() - st.board_foot(1).head<2>();
  const double f = fitted_rate(seg, segment_param(seg, "rate"));
  p.com += segment_param(seg, "amplitude") * std::sin(2 * M_PI * f * u) * across;
  return p;
}

Pose arm_swing(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const double f = fitted_rate(seg, segment_param(seg, "rate"));
  const double a = segment_param(seg, "amplitude") * kDeg * std::sin(2 * M_PI * f * u);
  const bool both = segment_word(seg, "phase") == "both";
  st.add(p, "lshoulder_y", a);
  st.add(p, "rshoulder_y", both ? a : -a);
  // the elbow bends more on the forward swing, straightens on the backward one
  const double amp = segment_param(seg, "amplitude") * kDeg;
  st.add(p, "lelbow", -0.15 * (amp - a));
  st.add(p, "relbow", -0.15 * (amp - (both ? a : -a)));
  return p;
}

Pose torso_twist(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const double f = fitted_rate(seg, segment_param(seg, "rate"));
  const double a = segment_param(seg, "amplitude") * kDeg * std::sin(2 * M_PI * f * u);
  st.add(p, "lumbar_z", 0.45 * a);
  st.add(p, "thoracic_z", 0.55 * a);
  st.add(p, "neck_z", -0.3 * a);
  st.add(p, "lshoulder_x", 0.2 * std::abs(a));
  st.add(p, "rshoulder_x", -0.2 * std::abs(a));
  return p;
}

Pose reach(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const double b = bump(fitted_rate(seg, segment_param(seg, "rate")), u);
  const std::string side = segment_word(seg, "side");
  const bool left = side != "right", right = side != "left";
  if (segment_word(seg, "height") == "high") {
    // arm overhead, elbow straight, a slight side bend toward a single reaching arm
    for (const auto& [use, s, sign] : {std::tuple{left, "l", 1.0}, std::tuple{right, "r", -1.0}}) {
      if (!use) continue;
      st.add(p, std::string(s) + "shoulder_y", -2.5 * b);
      st.add(p, std::string(s) + "shoulder_x", sign * 0.15 * b);
      st.add(p, std::string(s) + "elbow", 0.2 * b);
    }
    if (left != right) st.add(p, "lumbar_x", (left ? -1.0 : 1.0) * 0.1 * b);
    st.add(p, "lumbar_y", -0.05 * b);
  } else {
    // bend at the hips and spine and a little at the knees, arms down and forward
    p.pelvis_rpy.y() += 0.35 * b;
    p.pelvis_drop += 0.06 * b;
    st.add(p, "lumbar_y", 0.45 * b);
    st.add(p, "thoracic_y", 0.25 * b);
    for (const auto& [use, s] : {std::pair{left, "l"}, std::pair{right, "r"}}) {
      if (!use) continue;
      st.add(p, std::string(s) + "shoulder_y", -1.0 * b);
      st.add(p, std::string(s) + "elbow", 0.15 * b);
    }
  }
  return p;
}

// side is the stance leg; the other foot lifts straight up once the COM is over the stance foot
Pose one_leg_stand(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const int s = side_index(segment_word(seg, "side")), o = 1 - s;
  const double d = seg.duration;
  const double shift = phase(u, 0.3, 1.5) - phase(u, d - 1.8, 1.5);
  const double lift = phase(u, 1.9, 0.6) - phase(u, d - 2.5, 0.6);
  p.com += shift * (st.board_foot(s).head<2>() - p.com);
  p.foot[o].z() += segment_param(seg, "lift") * lift;
  p.bearing[o] = (u > 1.85 && u < d - 1.85) ? 0.0 : 1.0;
  st.add(p, "lshoulder_x", 0.3 * shift);
  st.add(p, "rshoulder_x", -0.3 * shift);
  return p;
}

// a foot carried from one spot to another over [t0, t0 + len]: it rises straight up to
// kStepClearance above the higher of the two, crosses, and comes straight down, so that its sole
// clears the plate edge on the way off a board and on the way back onto it
Eigen::Vector3d foot_transfer(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double u,
                              double t0, double len) {
  const double top = std::max(from.z(), to.z()) + kStepClearance;
  const double rise = phase(u, t0, 0.4 * len);
  const double cross = phase(u, t0 + 0.2 * len, 0.6 * len);
  const double fall = phase(u, t0 + 0.6 * len, 0.4 * len);
  Eigen::Vector3d p = from + cross * (to - from);
  p.z() = from.z() + (top - from.z()) * rise - (top - to.z()) * fall;
  return p;
}

// side is the moving foot: weight to the other foot, a pause, the step to the floor, the weight
// shared as soon as the foot is down, then back: the weight off the floor foot, a pause, the step
// onto the board and the weight back at once (the minimum duration, 9 s, holds the shared weight
// for 0.05 s)
Pose step_off(const Stage& st, const MotionSegment& seg, double u) {
  Pose p = st.neutral();
  const int m = side_index(segment_word(seg, "side")), s = 1 - m;
  const double d = seg.duration;
  const Eigen::Vector3d floor = st.floor_foot(m, segment_word(seg, "direction") == "out");
  const Eigen::Vector3d board = st.board_foot(m);
  const Eigen::Vector2d stance = st.board_foot(s).head<2>();
  const Eigen::Vector2d shared = stance + kSharedFraction * (floor.head<2>() - stance);
  // lift-off and touch-down of both steps
  const double off1 = kStepStartS, down1 = off1 + kStepS;
  const double down2 = d - kStepStartS, off2 = down2 - kStepS;
  const double to_stance = phase(u, 0.3, kShiftS) - phase(u, down2, kShiftS);
  const double to_shared = phase(u, down1, kShareS) - phase(u, off2 - kPauseS - kShareS, kShareS);
  const double away = phase(u, off1, kStepS) - phase(u, off2, kStepS);
  p.com += to_stance * (stance - p.com) + to_shared * (shared - stance);
  p.foot[m] = u < 0.5 * d ? foot_transfer(board, floor, u, off1, kStepS)
                          : foot_transfer(floor, board, u, off2, kStepS);
  // the moving foot leaves the support plan once almost all the weight has left it (a foot kept
  // in the plan with almost no load cannot realize its planned shear, and the unbalanced roll
  // tipped the trunk) and joins it again the moment it touches down, before any weight comes to it
  const double share = 0.5 * (1 - to_stance) + kSharedFraction * to_shared;
  const bool planned = u < off1 ? share > kMinPlannedShare
                     : u < down1 ? false
                     : u < 0.5 * d ? true
                     : u < off2 ? share > kMinPlannedShare
                     : u >= down2;
  p.bearing[m] = planned ? 1.0 : 0.0;
  // a little hip and spine flexion keeps the stance shank upright while the pelvis sinks
  // and a side bend toward the stance foot lets the pelvis sit closer to the moving one
  // (out), or a deeper forward bend and a pelvis turn let it sit behind the stance foot (back)
  const bool out = segment_word(seg, "direction") == "out";
  p.pelvis_rpy.y() += (out ? 0.15 : 0.3) * away;
  st.add(p, "lumbar_y", (out ? 0.6 : 0.8) * away);
  st.add(p, "thoracic_y", (out ? 0.2 : 0.4) * away);
  if (out) {
    st.add(p, "lumbar_x", (m == 0 ? 0.2 : -0.2) * away);
    st.add(p, "thoracic_x", (m == 0 ? 0.15 : -0.15) * away);
  } else {
    p.pelvis_rpy.z() += (m == 0 ? 0.25 : -0.25) * away;
    st.add(p, "lumbar_z", (m == 0 ? -0.12 : 0.12) * away);
    st.add(p, "thoracic_z", (m == 0 ? -0.13 : 0.13) * away);
  }
  p.com.x() -= (out ? 0.04 : 0.06) * away;
  st.add(p, "lshoulder_x", 0.25 * to_stance);
  st.add(p, "rshoulder_x", -0.25 * to_stance);
  return p;
}

// a uniform draw in [lo, hi) that is the same on every platform
double draw(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

// freeform: a seeded random sequence of the gentler primitives with safe parameters
std::vector<MotionSegment> expand_freeform(const MotionSegment& seg, std::uint64_t seed, std::size_t index) {
  std::mt19937_64 rng(seed ^ (0x9E3779B97F4A7C15ULL * (index + 1)));
  const int n = std::max(1, static_cast<int>(std::lround(seg.duration / segment_param(seg, "segment_s"))));
  std::vector<double> weights;
  double total = 0;
  for (int i = 0; i < n; ++i) total += weights.emplace_back(draw(rng, 0.8, 1.2));
  static const char* kTypes[] = {"quiet_stand", "squat", "lean", "weight_shift", "arm_swing",
                                 "torso_twist", "reach"};
  std::vector<MotionSegment> out;
  for (int i = 0; i < n; ++i) {
    MotionSegment m;
    m.type = kTypes[rng() % 7];
    m.duration = seg.duration * weights[static_cast<std::size_t>(i)] / total;
    m.line = seg.line;
    if (m.type == "quiet_stand") {
      m.params["sway_cm"] = draw(rng, 0.3, 1.0);
    } else if (m.type == "squat") {
      m.params["depth"] = draw(rng, 0.08, 0.22);
      m.params["rate"] = draw(rng, 0.3, 0.6);
    } else if (m.type == "lean") {
      m.params["direction"] = draw(rng, -180.0, 180.0);
      m.params["amplitude"] = draw(rng, 4.0, 12.0);
      m.params["rate"] = draw(rng, 0.2, 0.4);
      m.params["com_shift"] = draw(rng, 0.0, 0.03);
    } else if (m.type == "weight_shift") {
      m.params["amplitude"] = draw(rng, 0.1, 0.3);
      m.params["rate"] = draw(rng, 0.2, 0.4);
    } else if (m.type == "arm_swing") {
      m.params["amplitude"] = draw(rng, 15.0, 40.0);
      m.params["rate"] = draw(rng, 0.5, 1.0);
      m.text["phase"] = (rng() & 1) ? "both" : "alternate";
    } else if (m.type == "torso_twist") {
      m.params["amplitude"] = draw(rng, 10.0, 25.0);
      m.params["rate"] = draw(rng, 0.2, 0.4);
    } else {
      m.params["rate"] = draw(rng, 0.2, 0.4);
      m.text["height"] = (rng() & 1) ? "high" : "low";
      static const char* kSides[] = {"left", "right", "both"};
      m.text["side"] = kSides[rng() % 3];
    }
    out.push_back(std::move(m));
  }
  return out;
}

Pose evaluate(const Stage& st, const MotionSegment& seg, double u) {
  if (seg.type == "quiet_stand") return quiet_stand(st, seg, u);
  if (seg.type == "squat") return squat(st, seg, u);
  if (seg.type == "lean") return lean(st, seg, u);
  if (seg.type == "weight_shift") return weight_shift(st, seg, u);
  if (seg.type == "arm_swing") return arm_swing(st, seg, u);
  if (seg.type == "torso_twist") return torso_twist(st, seg, u);
  if (seg.type == "reach") return reach(st, seg, u);
  if (seg.type == "one_leg_stand") return one_leg_stand(st, seg, u);
  return step_off(st, seg, u);
}

// A segment as built by hand (not through parse_scenario) gets the same checks as a parsed one.
void check_segment(const Scenario& scenario, const MotionSegment& seg) {
  const auto fail = [&](const std::string& reason) {
    throw ScenarioError(scenario.file.string(), seg.line, "motion segment '" + seg.type + "': " + reason);
  };
  const PrimitiveSpec* spec = find_primitive(seg.type);
  if (spec == nullptr) fail("unknown motion type");
  if (!(seg.duration >= spec->min_duration) || seg.duration > 600)
    fail("duration must be between " + std::to_string(spec->min_duration) + " and 600 s");
  for (const auto& entry : seg.params) {
    // named copies: lambdas may not capture structured bindings before C++20 in clang 14
    const std::string& name = entry.first;
    const double value = entry.second;
    const auto p = std::find_if(spec->params.begin(), spec->params.end(),
                                [&](const PrimitiveParam& q) { return q.name == name; });
    const auto w = std::find_if(spec->words.begin(), spec->words.end(),
                                [&](const PrimitiveWord& q) { return q.name == name && q.numeric_ok; });
    if (p == spec->params.end() && w == spec->words.end()) fail("unknown parameter '" + name + "'");
    if (p != spec->params.end() && !(value >= p->min && value <= p->max))
      fail("parameter '" + name + "' out of range");
    if (!std::isfinite(value)) fail("parameter '" + name + "' is not finite");
  }
  for (const auto& entry : seg.text) {
    const std::string& name = entry.first;
    const std::string& value = entry.second;
    const auto w = std::find_if(spec->words.begin(), spec->words.end(),
                                [&](const PrimitiveWord& q) { return q.name == name; });
    if (w == spec->words.end()) fail("unknown parameter '" + name + "'");
    if (!w->allowed.empty() && std::find(w->allowed.begin(), w->allowed.end(), value) == w->allowed.end())
      fail("parameter '" + name + "' has an unknown value '" + value + "'");
  }
  for (const PrimitiveWord& w : spec->words)
    if (w.default_value.empty() && !seg.text.count(w.name)) fail("missing parameter '" + w.name + "'");
}

// one segment of the flat timeline; freeform expands into its pieces
struct Leaf {
  MotionSegment segment;
  double start = 0;
  std::shared_ptr<const BvhTrack> track;  // bvh segments only
};

// the error for a pose the solver cannot reach: when, in the clip if a clip plays, and what
[[noreturn]] void unreachable(const Scenario& scenario, const Leaf* active, double t, PoseSolver& solver,
                              const Pose& pose, const Eigen::VectorXd& q) {
  std::ostringstream os;
  os << "at t = " << t << " s";
  if (active != nullptr && active->track) {
    const double u = std::clamp(t - active->start, 0.0, active->track->clip_s);
    os << " (clip time " << u + active->track->clip_start_s << " s of " << active->track->clip << ")";
  } else if (active != nullptr) {
    os << " (" << t - active->start << " s into the " << active->segment.type << " segment)";
  }
  os << ": " << solver.explain(pose, q);
  throw ScenarioError(scenario.file.string(), active ? active->segment.line : 0, os.str());
}

}  // namespace

ReferenceMotion make_reference(const Scenario& scenario, const Humanoid& humanoid) {
  std::vector<Leaf> leaves;
  double start = scenario.calibration_s;
  for (std::size_t i = 0; i < scenario.motion.size(); ++i) {
    const MotionSegment& seg = scenario.motion[i];
    check_segment(scenario, seg);
    if (seg.type == "freeform") {
      double t = start;
      for (MotionSegment& piece : expand_freeform(seg, scenario.seed, i)) {
        const double d = piece.duration;
        leaves.push_back({std::move(piece), t, nullptr});
        t += d;
      }
    } else {
      leaves.push_back({seg, start, nullptr});
    }
    start += seg.duration;
  }

  const Stage stage(scenario, humanoid);
  for (Leaf& leaf : leaves)
    if (leaf.segment.type == "bvh") leaf.track = reference::bvh_track(stage, leaf.segment);
  PoseSolver solver(humanoid);
  ReferenceMotion ref;
  ref.dt = kDt;
  for (const Leaf& leaf : leaves)
    if (leaf.track) ref.notes.push_back(leaf.track->note);
  const auto frames = static_cast<std::size_t>(std::llround(scenario.duration() / kDt)) + 1;
  ref.qpos.reserve(frames);
  ref.support.reserve(frames);
  Eigen::VectorXd q = solver.initial();
  for (std::size_t k = 0; k < frames; ++k) {
    const double t = static_cast<double>(k) * kDt;
    // fold the blends: each segment fades in over its window on top of what came before
    Pose pose = stage.tpose();
    const Leaf* active = nullptr;
    for (std::size_t i = 0; i < leaves.size(); ++i) {
      const double window = i == 0 ? kFromTPoseS : kBlendS;
      const double from = i == 0 ? leaves[i].start : leaves[i].start - 0.5 * kBlendS;
      const double w = smoothstep((t - from) / window);
      if (w <= 0) break;
      const double u = t - leaves[i].start;
      const Pose next = leaves[i].track ? reference::track_pose(*leaves[i].track, u)
                                        : evaluate(stage, leaves[i].segment, u);
      pose = w >= 1 ? next : blend(pose, next, w);
      active = &leaves[i];
    }
    if (solver.solve(pose, q) > kFootTolerance) unreachable(scenario, active, t, solver, pose, q);
    ref.qpos.push_back(q);
    ref.support.push_back({pose.bearing[0] > 0.5, pose.bearing[1] > 0.5});
  }
  return ref;
}

}  // namespace forcecap
