// Internal to the BVH retargeting (sim/bvh_retarget.cc, sim/bvh_decompose.cc, sim/bvh_check.cc):
// how a humanoid body is driven, the decomposition of a rotation into its hinges, and the checks
// of the reference pose's size and of the retargeted motion.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "sim/bvh.h"

namespace forcecap::bvh_detail {

constexpr double kPi = 3.14159265358979323846;

// one body of the humanoid and how it is driven
struct RigBody {
  int parent = -1;            // index in the rig (parents first), -1 for the world
  bool root = false;
  std::vector<int> hinges;    // model joint ids, in the body's order
  std::vector<Eigen::Vector3d> axes;  // their world axes at qpos zero
  std::string group;          // the joint group, "" when welded
  int bvh = -1;               // the driving BVH joint, -1 when unmapped
  int bone_from = -1;         // the BVH bone whose direction the segment follows
  int bone_to = -1;
  int end_body = -1;          // the humanoid segment's far end: a child body or a site
  int end_site = -1;
  Eigen::Vector3d rest_dir = Eigen::Vector3d::UnitZ();  // the segment direction at qpos zero
  bool virtual_end = false;   // the segment is rest_dir in the body frame, not to its end
  // a limb whose child turns about one hinge (upper arm, thigh): that child, the sign of its
  // hinge's bending, and for a leg the foot below it with the sign that relates the foot's
  // direction to the hinge axis (see swivel())
  int hinge_child = -1;
  double hinge_sign = 1;
  int foot = -1;
  double foot_sign = 1;
  // from the BVH joint's global rotation (file axes) to the body's world rotation, fixed at the
  // reference pose: G_j(r)^T C^T F_bvh(r) F_hum^T
  Eigen::Matrix3d offset = Eigen::Matrix3d::Identity();
};

inline Eigen::Matrix3d axis_rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis).toRotationMatrix();
}

// an angle wrapped to (-pi, pi]
double wrap(double a);

// Angles about the body's hinge axes (applied in order) that best reproduce local rotation l
// (the body's rotation relative to its parent): three hinges as Euler angles, of the two
// solutions the one that leaves the joint ranges least, then the one nearer `prev` (qpos, may be
// null), and when both leave them the segment's direction first; two hinges as the first two
// Euler angles; one hinge as the angle that brings the segment closest to its direction.
std::vector<double> decompose(const Eigen::Matrix3d& l, const RigBody& body, const mjModel* m,
                              const Eigen::VectorXd* prev);

// Below this length (metres) a bone is a twist, share or zero End Site bone: it gives no
// direction, and the bone search descends past it.
constexpr double kMinBoneM = 0.01;

// The reference pose's size in metres and the units that gave it.
struct ReferenceSize {
  BvhUnits units = BvhUnits::kMetres;
  bool detected = false;
  double metres_per_unit = 1;
  double height_m = 0;          // extent of all joints and End Sites along up
  double hip_height_m = 0;      // the hip joints' midpoint above the lowest point
};

// Units and size of the reference pose `ref` (global poses, file units), over the root group's
// joint and its descendants (an extra root above the hips, often at the floor's origin, is not
// the actor); `root`, `lhip`, `rhip` are BVH joint indices or -1. Throws BvhError when the size
// is not a standing person's (height outside 1.0..2.3 m or hip height outside 0.4..1.3 m),
// naming the units and the reference pose.
ReferenceSize reference_size(const BvhClip& clip, const JointMap& map,
                             const std::vector<Eigen::Isometry3d>& ref, int root, int lhip,
                             int rhip);

// Throws BvhError when the humanoid's leg is not 0.5..2 times the actor's (both in metres).
void check_body_ratio(const BvhClip& clip, const JointMap& map, double ratio);

// Throws BvhError when the toes point backward at the reference pose (left and right swapped,
// or a wrong `forward:`); `toe_forward` is the mean of forward . (toe - ankle) / |toe - ankle|.
void check_toes_forward(const JointMap& map, double toe_forward, const std::string& source);

// Throws BvhError naming every segment over threshold_deg, its worst angle and clip time.
void enforce_check(const BvhClip& clip, const JointMap& map,
                   const std::vector<SegmentCheck>& segments, double threshold_deg);

}  // namespace forcecap::bvh_detail
