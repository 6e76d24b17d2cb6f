// Reference motions: a T-pose for calibration, then the scenario's motion primitives in order,
// blended smoothly. Each primitive asks for a Pose (upper-body angles, pelvis tilt and height, a
// COM target and two foot targets); a leg IK pins the feet and the pelvis is shifted until the
// whole-body COM sits on the target.
#include "sim/reference.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "recon/contract/board_geometry.h"
#include "recon/contract/data_paths.h"
#include "recon/body/kinematics.h"
#include "recon/contract/samples.h"
#include "sim/bvh.h"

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

constexpr double kDt = 0.01;
constexpr double kBlendS = 0.5;        // between segments
constexpr double kFromTPoseS = 1.0;    // from the calibration T-pose to the first segment
constexpr double kDeg = M_PI / 180.0;
constexpr double kFootTolerance = 1e-3;  // m: a stance foot further off its target is an error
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

// What a primitive asks for at one instant.
struct Pose {
  Eigen::VectorXd hinges;                 // hinge angles; the leg entries are solved, not taken
  Eigen::Vector3d pelvis_rpy = Eigen::Vector3d::Zero();  // roll (x), pitch (y), yaw (z), rad
  double pelvis_drop = 0;                 // m below the straight-legged standing height
  Eigen::Vector2d com = Eigen::Vector2d::Zero();
  std::array<Eigen::Vector3d, 2> foot;    // sole centre targets, world
  std::array<double, 2> bearing{1.0, 1.0};  // 1 while the foot carries load
};

Pose blend(const Pose& a, const Pose& b, double w) {
  Pose p;
  p.hinges = (1 - w) * a.hinges + w * b.hinges;
  p.pelvis_rpy = (1 - w) * a.pelvis_rpy + w * b.pelvis_rpy;
  p.pelvis_drop = (1 - w) * a.pelvis_drop + w * b.pelvis_drop;
  p.com = (1 - w) * a.com + w * b.com;
  for (int i = 0; i < 2; ++i) {
    p.foot[i] = (1 - w) * a.foot[i] + w * b.foot[i];
    p.bearing[i] = (1 - w) * a.bearing[i] + w * b.bearing[i];
  }
  return p;
}

// Constants of the body and the rig that every primitive reads.
class Stage {
 public:
  Stage(const Scenario& scenario, const Humanoid& humanoid) : scenario_(scenario), humanoid_(humanoid) {
    for (std::size_t i = 0; i < humanoid.joints.size(); ++i) hinge_[humanoid.joints[i].name] = static_cast<int>(i);
    for (int b = 0; b < 2; ++b) {
      const BoardPose& pose = scenario.boards[static_cast<std::size_t>(b)];
      board_foot_[b] = Eigen::Vector3d(pose.x, pose.y, kBoardSurfaceHeight);
    }
    // a little knee bend; the solver lowers the pelvis further when a foot is far from its hip
    base_drop_ = 0.02;

    neutral_.hinges = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(humanoid.joints.size()));
    add(neutral_, "lshoulder_x", 0.12);
    add(neutral_, "rshoulder_x", -0.12);
    add(neutral_, "lelbow", -0.2);
    add(neutral_, "relbow", -0.2);
    neutral_.pelvis_drop = base_drop_;
    neutral_.foot = board_foot_;
    neutral_.com = 0.5 * (board_foot_[0].head<2>() + board_foot_[1].head<2>());

    tpose_ = neutral_;
    tpose_.hinges.setZero();
    add(tpose_, "lshoulder_x", M_PI / 2);
    add(tpose_, "rshoulder_x", -M_PI / 2);
  }

  void add(Pose& p, const std::string& joint, double value) const {
    p.hinges(hinge_.at(joint)) += value;
  }
  const Scenario& scenario() const { return scenario_; }
  const Humanoid& humanoid() const { return humanoid_; }
  const Pose& neutral() const { return neutral_; }
  const Pose& tpose() const { return tpose_; }
  const Eigen::Vector3d& board_foot(int i) const { return board_foot_[i]; }

  // where a foot stepping off its board lands on the floor
  Eigen::Vector3d floor_foot(int i, bool out) const {
    const BoardPose& pose = scenario_.boards[static_cast<std::size_t>(i)];
    const Eigen::Matrix3d r = board_rotation(pose);
    const Eigen::Vector2d dir = out ? Eigen::Vector2d(0, i == 0 ? 1 : -1) : Eigen::Vector2d(-1, 0);
    // half extent of the plate along dir, then clearance and half the foot
    const Eigen::Vector2d bx = r.block<2, 1>(0, 0), by = r.block<2, 1>(0, 1);
    const double plate = 0.5 * kBoardPlateSizeX * std::abs(bx.dot(dir)) +
                         0.5 * kBoardPlateSizeY * std::abs(by.dot(dir));
    const double foot = out ? 0.5 * humanoid_.foot_width : 0.5 * humanoid_.foot_length;
    const Eigen::Vector2d xy = board_foot_[i].head<2>() + (plate + 0.01 + foot) * dir;
    return {xy.x(), xy.y(), 0.0};
  }

 private:
  const Scenario& scenario_;
  const Humanoid& humanoid_;
  std::map<std::string, int> hinge_;
  std::array<Eigen::Vector3d, 2> board_foot_;
  double base_drop_ = 0;
  Pose neutral_;
  Pose tpose_;
};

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
  st.add(p, "lshoulder_y", -4.0 * drop);
  st.add(p, "rshoulder_y", -4.0 * drop);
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

// A retargeted BVH clip as poses at the reference rate: the clip's upper body and pelvis tilt, its
// stance feet pinned to the boards, its swing feet moved relative to where they left the ground
// and lifted by the board height, the COM over the feet that stay down.
using Track = std::vector<Pose>;

std::shared_ptr<const Track> bvh_track(const Stage& st, const MotionSegment& seg) {
  const Scenario& scenario = st.scenario();
  const std::filesystem::path dir = scenario.file.parent_path();
  std::vector<Eigen::VectorXd> frames;
  try {
    const BvhClip clip = load_bvh(resolve_clip_path(dir, segment_word(seg, "file")));
    const JointMap map = load_joint_map(resolve_clip_path(dir, segment_word(seg, "map")));
    frames = retarget_bvh(clip, map, st.humanoid(), kDt);
  } catch (const std::exception& e) {
    throw ScenarioError(scenario.file.string(), seg.line, std::string("bvh segment: ") + e.what());
  }
  if (frames.empty()) throw ScenarioError(scenario.file.string(), seg.line, "bvh segment: the clip has no frames");

  // sole positions in the clip, their lowest heights and which frames are stance
  const BodyModel model(st.humanoid());
  BodyData data(model);
  const int sites[2] = {model.site("lfoot"), model.site("rfoot")};
  const std::size_t n = frames.size();
  std::array<std::vector<Eigen::Vector3d>, 2> sole;
  std::array<double, 2> lowest{1e9, 1e9};
  for (const Eigen::VectorXd& q : frames) {
    set_state(model, data, q);
    for (int f = 0; f < 2; ++f) {
      sole[f].push_back(site_position(model, data, sites[f]));
      lowest[f] = std::min(lowest[f], sole[f].back().z());
    }
  }
  std::array<std::vector<bool>, 2> stance;
  for (int f = 0; f < 2; ++f)
    for (std::size_t k = 0; k < n; ++k) stance[f].push_back(sole[f][k].z() - lowest[f] < 0.02);

  // a swing foot moves by its displacement since it last stood (or before it first stands)
  const auto anchor = [&](int f, std::size_t k) {
    for (std::size_t j = k + 1; j-- > 0;)
      if (stance[f][j]) return sole[f][j];
    for (std::size_t j = k; j < n; ++j)
      if (stance[f][j]) return sole[f][j];
    return sole[f][0];
  };
  // the COM target leaves a foot 0.6 s before it lifts, then is smoothed over 0.5 s twice
  constexpr std::size_t kLead = 60, kHalf = 25;
  std::vector<Eigen::Vector2d> com(n);
  for (std::size_t k = 0; k < n; ++k) {
    bool down[2];
    for (int f = 0; f < 2; ++f) {
      down[f] = true;
      for (std::size_t j = k; j < std::min(n, k + kLead); ++j) down[f] = down[f] && stance[f][j];
    }
    if (down[0] == down[1]) {
      com[k] = st.neutral().com;
    } else {
      com[k] = st.board_foot(down[0] ? 0 : 1).head<2>();
    }
  }
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<Eigen::Vector2d> smooth(n);
    for (std::size_t k = 0; k < n; ++k) {
      Eigen::Vector2d sum = Eigen::Vector2d::Zero();
      for (std::size_t j = k >= kHalf ? k - kHalf : 0; j <= std::min(n - 1, k + kHalf); ++j) sum += com[j];
      const std::size_t count = std::min(n - 1, k + kHalf) - (k >= kHalf ? k - kHalf : 0) + 1;
      smooth[k] = sum / static_cast<double>(count);
    }
    com = smooth;
  }

  auto track = std::make_shared<Track>();
  const Eigen::Index hinges = static_cast<Eigen::Index>(st.humanoid().joints.size());
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::VectorXd& q = frames[k];
    Pose p = st.neutral();
    p.hinges = q.segment(7, hinges);
    const double w = q(3), x = q(4), y = q(5), z = q(6);
    p.pelvis_rpy = Eigen::Vector3d(std::atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)),
                                   std::asin(std::clamp(2 * (w * y - z * x), -1.0, 1.0)),
                                   std::atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)));
    p.pelvis_drop = 0.02 + st.humanoid().standing_root_height - q(2);
    p.com = com[k];
    for (int f = 0; f < 2; ++f) {
      p.bearing[f] = stance[f][k] ? 1.0 : 0.0;
      if (stance[f][k]) continue;
      Eigen::Vector2d moved = (sole[f][k] - anchor(f, k)).head<2>();
      if (moved.norm() > 0.25) moved *= 0.25 / moved.norm();
      p.foot[f] = st.board_foot(f) + Eigen::Vector3d(moved.x(), moved.y(), sole[f][k].z() - lowest[f]);
    }
    track->push_back(std::move(p));
  }
  return track;
}

Pose track_pose(const Track& track, double u) {
  const double x = std::clamp(u / kDt, 0.0, static_cast<double>(track.size() - 1));
  const std::size_t i = static_cast<std::size_t>(std::floor(x));
  if (i + 1 >= track.size()) return track.back();
  return blend(track[i], track[i + 1], x - static_cast<double>(i));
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

// The pose solver: leg IK for both feet inside a loop that moves the pelvis under the COM target.
class Solver {
 public:
  explicit Solver(const Humanoid& humanoid)
      : humanoid_(humanoid), model_(humanoid), data_(model_), jacp_(3, model_.nv()), jacr_(3, model_.nv()) {
    const char* sides[2] = {"l", "r"};
    const char* leg[6] = {"hip_x", "hip_y", "hip_z", "knee", "ankle_x", "ankle_y"};
    for (int f = 0; f < 2; ++f) {
      foot_site_[f] = model_.site((std::string(sides[f]) + "foot").c_str());
      for (int j = 0; j < 6; ++j) {
        const std::string name = std::string(sides[f]) + leg[j];
        leg_qpos_[f][j] = model_.qpos_index(name);
        leg_dof_[f][j] = model_.dof_index(name);
        const auto it = std::find_if(humanoid.joints.begin(), humanoid.joints.end(),
                                     [&](const HumanoidJoint& h) { return h.name == name; });
        lower_[f][j] = it->lower;
        upper_[f][j] = it->upper;
      }
    }
    for (const HumanoidJoint& j : humanoid.joints) hinge_qpos_.push_back(model_.qpos_index(j.name));

    // leg geometry at qpos zero: hip offsets in the pelvis frame, sole centre to ankle, leg length
    Eigen::VectorXd zero = Eigen::VectorXd::Zero(model_.nq());
    zero(2) = humanoid.standing_root_height;
    zero(3) = 1;
    set_state(model_, data_, zero);
    for (int f = 0; f < 2; ++f) {
      const std::string s = sides[f];
      const Eigen::Vector3d hip = site_position(model_, data_, model_.site(("kin_" + s + "hip").c_str()));
      const Eigen::Vector3d ankle = site_position(model_, data_, model_.site(("kin_" + s + "foot").c_str()));
      hip_offset_[f] = hip - zero.head<3>();
      sole_to_ankle_[f] = ankle - site_position(model_, data_, foot_site_[f]);
      leg_length_ = (hip - ankle).norm();
    }
  }

  // A standing start: knees slightly bent, feet flat.
  Eigen::VectorXd initial() const {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model_.nq());
    q(2) = humanoid_.standing_root_height;
    q(3) = 1;
    for (int f = 0; f < 2; ++f) {
      q(leg_qpos_[f][1]) = -0.15;
      q(leg_qpos_[f][3]) = 0.3;
      q(leg_qpos_[f][5]) = -0.15;
    }
    return q;
  }

  // Solves the pose in place, warm-started from q. Returns the largest foot position error.
  double solve(const Pose& pose, Eigen::VectorXd& q) {
    const Eigen::Quaterniond rot = Eigen::AngleAxisd(pose.pelvis_rpy.z(), Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(pose.pelvis_rpy.y(), Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(pose.pelvis_rpy.x(), Eigen::Vector3d::UnitX());
    q(3) = rot.w(), q(4) = rot.x(), q(5) = rot.y(), q(6) = rot.z();
    for (std::size_t i = 0; i < hinge_qpos_.size(); ++i) {
      if (is_leg(hinge_qpos_[i])) continue;
      const HumanoidJoint& j = humanoid_.joints[i];
      q(hinge_qpos_[i]) = std::clamp(pose.hinges(static_cast<Eigen::Index>(i)), j.lower, j.upper);
    }
    const double wanted_z = humanoid_.standing_root_height + kBoardSurfaceHeight - pose.pelvis_drop;
    double error = 0;
    for (int outer = 0; outer < 60; ++outer) {
      q(2) = reachable_root_height(pose, rot, q.head<2>(), wanted_z);
      error = std::max(solve_leg(0, pose.foot[0], q), solve_leg(1, pose.foot[1], q));
      set_state(model_, data_, q);
      const Eigen::Vector2d miss = pose.com - com(model_, data_).head<2>();
      if (miss.norm() < 1e-5) break;
      q.head<2>() += 1.15 * miss;
    }
    return error;
  }

  // The leg joints sitting at a limit, for error messages.
  std::string limited_joints(const Eigen::VectorXd& q) const {
    std::string out;
    for (int f = 0; f < 2; ++f)
      for (int j = 0; j < 6; ++j) {
        const double v = q(leg_qpos_[f][j]);
        if (v <= lower_[f][j] + 1e-9 || v >= upper_[f][j] - 1e-9)
          out += (out.empty() ? "" : ", ") + humanoid_.joints[static_cast<std::size_t>(leg_qpos_[f][j] - 7)].name;
      }
    return out.empty() ? "none" : out;
  }

 private:
  bool is_leg(int qpos_index) const {
    for (int f = 0; f < 2; ++f)
      for (int j = 0; j < 6; ++j)
        if (leg_qpos_[f][j] == qpos_index) return true;
    return false;
  }

  // damped Gauss-Newton on the six leg DOFs: sole centre on target, foot flat and facing +x
  double solve_leg(int f, const Eigen::Vector3d& target, Eigen::VectorXd& q) {
    double position_error = 0;
    for (int it = 0; it < 50; ++it) {
      set_state(model_, data_, q);
      const Eigen::Vector3d ep = target - site_position(model_, data_, foot_site_[f]);
      const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(data_.d->site_xmat + 9 * foot_site_[f]);
      const Eigen::Vector3d er = 0.5 * (r.col(0).cross(Eigen::Vector3d::UnitX()) +
                                        r.col(1).cross(Eigen::Vector3d::UnitY()) +
                                        r.col(2).cross(Eigen::Vector3d::UnitZ()));
      position_error = ep.norm();
      if (position_error < 1e-8 && er.norm() < 1e-7) break;
      site_jacobian(model_, data_, foot_site_[f], jacp_, &jacr_);
      Eigen::Matrix<double, 6, 6> j;
      for (int c = 0; c < 6; ++c) {
        j.block<3, 1>(0, c) = jacp_.col(leg_dof_[f][c]);
        j.block<3, 1>(3, c) = jacr_.col(leg_dof_[f][c]);
      }
      Eigen::Matrix<double, 6, 1> e;
      e << ep, er;
      const Eigen::Matrix<double, 6, 6> h = j.transpose() * j + 1e-9 * Eigen::Matrix<double, 6, 6>::Identity();
      Eigen::Matrix<double, 6, 1> dq = h.ldlt().solve(j.transpose() * e);
      if (dq.norm() > 0.3) dq *= 0.3 / dq.norm();
      for (int c = 0; c < 6; ++c)
        q(leg_qpos_[f][c]) = std::clamp(q(leg_qpos_[f][c]) + dq(c), lower_[f][c], upper_[f][c]);
    }
    return position_error;
  }

  // the wanted root height, lowered smoothly where a hip would be too far from its ankle target
  // (the leg then keeps a knee bend of about 20 degrees)
  double reachable_root_height(const Pose& pose, const Eigen::Quaterniond& rot, const Eigen::Vector2d& root_xy,
                               double wanted_z) const {
    double z = wanted_z;
    const double reach = 0.985 * leg_length_;
    for (int f = 0; f < 2; ++f) {
      const Eigen::Vector3d hip_rel = rot * hip_offset_[f];
      const Eigen::Vector3d ankle = pose.foot[f] + sole_to_ankle_[f];
      const double h = (root_xy + hip_rel.head<2>() - ankle.head<2>()).norm();
      const double cap = ankle.z() + std::sqrt(std::max(0.0, reach * reach - h * h)) - hip_rel.z();
      z = smooth_min(z, cap);
    }
    return z;
  }

  // min with a rounded corner (log-sum-exp, 1/300 m wide) so the pelvis height stays smooth
  static double smooth_min(double a, double b) {
    constexpr double k = 300.0;
    return std::min(a, b) - std::log1p(std::exp(-k * std::abs(a - b))) / k;
  }

  const Humanoid& humanoid_;
  BodyModel model_;
  BodyData data_;
  Jacobian3 jacp_, jacr_;
  int foot_site_[2] = {-1, -1};
  int leg_qpos_[2][6] = {};
  int leg_dof_[2][6] = {};
  double lower_[2][6] = {}, upper_[2][6] = {};
  std::vector<int> hinge_qpos_;
  std::array<Eigen::Vector3d, 2> hip_offset_;
  std::array<Eigen::Vector3d, 2> sole_to_ankle_;
  double leg_length_ = 0;
};

}  // namespace

ReferenceMotion make_reference(const Scenario& scenario, const Humanoid& humanoid) {
  // the flat list of segments with their start times; freeform expands into its pieces
  struct Leaf {
    MotionSegment segment;
    double start = 0;
    std::shared_ptr<const Track> track;  // bvh segments only
  };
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
    if (leaf.segment.type == "bvh") leaf.track = bvh_track(stage, leaf.segment);
  Solver solver(humanoid);
  ReferenceMotion ref;
  ref.dt = kDt;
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
      const Pose next = leaves[i].track ? track_pose(*leaves[i].track, u) : evaluate(stage, leaves[i].segment, u);
      pose = w >= 1 ? next : blend(pose, next, w);
      active = &leaves[i];
    }
    const double error = solver.solve(pose, q);
    if (error > kFootTolerance) {
      std::ostringstream os;
      os << "the feet cannot reach their targets at t = " << t << " s (off by " << error * 1000
         << " mm; leg joints at a limit: " << solver.limited_joints(q)
         << "): the motion is too large for this subject";
      throw ScenarioError(scenario.file.string(), active ? active->segment.line : 0, os.str());
    }
    ref.qpos.push_back(q);
    ref.support.push_back({pose.bearing[0] > 0.5, pose.bearing[1] > 0.5});
  }
  return ref;
}

}  // namespace forcecap
