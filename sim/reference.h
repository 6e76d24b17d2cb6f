// Reference motions: the kinematic trajectory the simulated subject tries to follow.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "recon/body/humanoid.h"
#include "sim/scenario.h"

namespace forcecap {

struct ReferenceMotion {
  double dt = 0.01;                      // s between frames
  std::vector<Eigen::VectorXd> qpos;     // full humanoid qpos (root + hinges) per frame
  // Per frame and foot (0 left, 1 right): true while the foot is meant to bear load.
  std::vector<std::array<bool, 2>> support;
  // What a reader should know that is not an error, one line each: per bvh segment, what the
  // retargeting chose (forward axis and how it was found, reference pose, units, scale) and its
  // check's worst segments (docs/bvh.md).
  std::vector<std::string> notes;
  double duration() const { return dt * static_cast<double>(qpos.empty() ? 0 : qpos.size() - 1); }
  // Linear interpolation between frames (quaternion part normalized).
  Eigen::VectorXd at(double t) const;
};

// Builds the reference of a scenario: calibration T-pose, then every motion segment in order, feet
// kept on the boards and the COM kept over the support (method: docs/rig.md, "Reference motions").
// Throws ScenarioError naming the segment's line for a bad segment, an unreadable BVH clip or joint
// map, or a pose whose feet cannot reach their targets within 1 mm; that message gives the time (and
// the clip time in a bvh segment) and what is out of reach: the foot's reach, the pelvis yaw against
// the foot's heading, or a leg joint, each with the value needed against the limit.
ReferenceMotion make_reference(const Scenario& scenario, const Humanoid& humanoid);

}  // namespace forcecap
