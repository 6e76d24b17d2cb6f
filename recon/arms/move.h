// The Move source of the arm stage (paper section 5): the latest hand sphere positions (world, or
// camera frame mapped by the three-pose calibration) become hand targets of weight 1 while they
// are fresh; an invalid or stale hand gets weight 0 and a flag. Optional latency compensation
// extrapolates each hand along the velocity of its last two distinct samples. Details:
// docs/arms.md.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/arms/arm_model.h"
#include "recon/contract/samples.h"

namespace forcecap {

// The Move source's state: per hand the latest and previous distinct valid samples.
struct MoveState {
  std::array<double, 2> t{};
  std::array<double, 2> prev_t{};
  std::array<Eigen::Vector3d, 2> pos{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<Eigen::Vector3d, 2> prev_pos{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<int, 2> count{};     // valid distinct samples taken since reset
  std::array<bool, 2> invalid{};  // the last report said invalid: lost until a valid one
};

// Clears the history (the positions are kept, as they are unused until a new sample arrives).
void move_reset(MoveState& state);

// Takes the frame's latest Move sample (null: none) into the history and writes move_hand and
// move_weight of both hands into out, with kArmLeftHandLost / kArmRightHandLost for a lost hand.
// Allocates nothing.
void move_step(const ArmModel& model, MoveState& state, const HandSample* hands, double t,
               ArmTargets& out);

}  // namespace forcecap
