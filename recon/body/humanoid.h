// The humanoid body, generated for any height, mass and sex from de Leva's 1996 segment tables
// (models/anthropometry/deleva1996.csv). The same body serves the simulator (sim/ adds boards,
// actuators and sensors around it) and the reconstruction's kinematics.
//
// Structure (body name <- joint, hinge DOFs in qpos order):
//   pelvis     <- root (free joint: qpos root_x root_y root_z root_qw root_qx root_qy root_qz)
//   abdomen    <- lumbar_x lumbar_y lumbar_z
//   thorax     <- thoracic_x thoracic_y thoracic_z
//   head       <- neck_x neck_y neck_z
//   lupperarm  <- lshoulder_x lshoulder_y lshoulder_z      (then rupperarm, same)
//   lforearm   <- lelbow
//   lhand      (welded to the forearm)
//   lthigh     <- lhip_x lhip_y lhip_z                     (then rthigh, same)
//   lshank     <- lknee
//   lfoot      <- lankle_x lankle_y
// Every hinge axis is the world x, y or z axis at qpos zero (right-hand rule); qpos zero is upright
// standing, arms hanging at the sides, feet flat, soles at z = 0 when the root is at its
// standing height. Joint limits are human ranges.
// Sites: lhand_move/rhand_move (Move sphere centres), lhand_imu/rhand_imu (Wiimote frames),
// kin_<name> for the 15 skeleton joints (recon/contract/samples.h order and names), lheel/ltoe/rheel/rtoe
// (sole level), lfoot/rfoot (sole centre, the foot position of the truth stream).
// Geoms: only the foot boxes lfoot_geom/rfoot_geom collide with the boards.
// Signs (right-hand rule about world x forward, y left, z up at qpos zero): lumbar_y, thoracic_y,
// neck_y > 0 bend forward; shoulder_y < 0 raises the arm forward (flexion), elbow < 0 flexes;
// hip_y < 0 flexes the hip, knee > 0 flexes, ankle_y > 0 points the toes down; lshoulder_x and
// lhip_x > 0 abduct the left limb (the right side mirrors x and z). Full table: recon/body/humanoid.cc.
// IMU site frame (Wiimote as held): x distal along the hand, y toward the thumb, z = x cross y; at
// qpos zero x = world -z, y = world +x, z = world -y, both hands. The Move sphere and the IMU sit
// at the palm centre. kin_ sites: head centre, C7 (neck), mid trunk (torso), shoulder/elbow/hip/knee
// joint centres, palm centre (hands), ankle joint centre (feet).
// body_xml gives joint ranges in radians: the enclosing model needs <compiler angle="radian"/>.
// It carries explicit <inertial> elements (geoms add no mass) and no default classes.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace forcecap {

enum class Sex { kMale, kFemale };

struct Subject {
  double height = 1.75;  // m
  double mass = 70.0;    // kg
  Sex sex = Sex::kMale;
};

// One hinge DOF of the humanoid.
struct HumanoidJoint {
  std::string name;    // e.g. "lhip_x"
  std::string body;    // the body it moves
  double lower = 0;    // rad
  double upper = 0;    // rad
  double max_torque = 0;  // N m, for actuators sized to the subject
};

// One segment's inertial parameters as generated.
struct Segment {
  std::string body;
  double mass = 0;          // kg
  double length = 0;        // m, proximal to distal joint centre
  Eigen::Vector3d com_local = Eigen::Vector3d::Zero();  // COM in the body frame, m
  Eigen::Vector3d inertia = Eigen::Vector3d::Zero();    // principal moments, kg m^2
};

struct Humanoid {
  Subject subject;
  std::string body_xml;              // the <body name="pelvis"> ... </body> subtree
  std::vector<HumanoidJoint> joints; // hinges in qpos order after the 7 root coordinates
  std::vector<Segment> segments;
  double standing_root_height = 0;   // root z at which the soles touch z = 0
  double foot_length = 0;
  double foot_width = 0;
  double lateral_foot_offset = 0;    // |y| of each ankle at qpos zero
};

// Builds the humanoid. Throws std::invalid_argument for a height outside 1.2..2.2 m or a mass
// outside 30..150 kg.
Humanoid make_humanoid(const Subject& subject);

// The ten de Leva segment types, in the order of HumanoidVariation::segment: head, upper_trunk,
// middle_trunk, lower_trunk, upper_arm, forearm, hand, thigh, shank, foot.
inline constexpr int kNumSegmentTypes = 10;
const std::array<const char*, kNumSegmentTypes>& segment_type_names();

// How one person departs from de Leva's averages (the simulator's subject; sim/body_variation.h
// draws it, docs/rig.md "Body variation"). A bilateral segment type varies the same on both sides.
struct SegmentVariation {
  double length = 1;     // factor on the de Leva length, before the stature rescale
  double mass = 1;       // factor on the de Leva mass share, before the total mass is restored
  double com_shift = 0;  // added to the COM position, as a fraction of the segment length
};
struct HumanoidVariation {
  std::array<SegmentVariation, kNumSegmentTypes> segment{};
  double hip_width = 1;       // factor on the hip joint centres' spacing (0.10 H)
  double shoulder_width = 1;  // factor on the shoulder joint centres' spacing (0.20 H)
};

// A varied humanoid: segment lengths, masses and COM positions changed by the variation, then every
// length (segments and widths) scaled by one factor so that the standing height (sole to vertex)
// is still subject.height, and the segment masses scaled so that they sum to subject.mass. Joint
// limits, torques, radii of gyration and site rules are those of make_humanoid. Throws
// std::invalid_argument as make_humanoid does, and for a factor outside 0.5..1.5 or a COM shift
// that leaves the COM outside its segment.
Humanoid make_humanoid(const Subject& subject, const HumanoidVariation& variation);

// A complete MJCF model of the body alone (no floor, no actuators), for kinematics.
std::string standalone_mjcf(const Humanoid& humanoid);

// Column names of qpos: root_x root_y root_z root_qw root_qx root_qy root_qz q_<joint>...
std::vector<std::string> qpos_names(const Humanoid& humanoid);

}  // namespace forcecap
