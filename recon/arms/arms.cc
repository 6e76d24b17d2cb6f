#include "recon/arms/arms.h"

#include <stdexcept>
#include <string>

namespace forcecap {

ArmTracker::ArmTracker(const ArmModel& model)
    : body_pose_(Eigen::VectorXd::Zero(model.body().nq())), wiimote_(model) {
  out_.skeleton.fill(Eigen::Vector3d::Zero());
}

void ArmTracker::reset(const ArmModel& model, const Eigen::VectorXd& qpos) {
  if (qpos.size() != model.body().nq())
    throw std::invalid_argument("ArmTracker::reset: qpos has size " + std::to_string(qpos.size()) +
                                ", expected " + std::to_string(model.body().nq()));
  body_pose_ = qpos;
  wiimote_reset(model, wiimote_, body_pose_);
  move_reset(move_);
  const double t = out_.t;
  out_ = ArmTargets();
  out_.t = t;
  out_.skeleton.fill(Eigen::Vector3d::Zero());
}

const ArmTargets& ArmTracker::step(const ArmModel& model, const ArmFrameInput& input) {
  out_.t = input.t;
  out_.flags = kArmOk;
  if (input.body_pose != nullptr) {
    if (input.body_pose->size() != body_pose_.size())
      throw std::invalid_argument("ArmTracker::step: body pose has the wrong size");
    body_pose_ = *input.body_pose;
  }
  move_step(model, move_, input.hands, input.t, out_);
  wiimote_step(model, wiimote_, input.imu, input.imu_count, body_pose_, out_);
  kinect_step(model, input.skeleton, input.t, out_);
  fuse_hands(out_);
  return out_;
}

void fuse_hands(ArmTargets& out) {
  constexpr std::array<int, 2> kinect_hand = {static_cast<int>(SkeletonJoint::kLHand),
                                              static_cast<int>(SkeletonJoint::kRHand)};
  for (int h = 0; h < 2; ++h) {
    if (out.move_weight[h] > 0) {
      out.hand[h] = out.move_hand[h];
      out.hand_weight[h] = out.move_weight[h];
    } else if (out.skeleton_weight[kinect_hand[h]] > 0) {
      out.hand[h] = out.skeleton[kinect_hand[h]];
      out.hand_weight[h] = out.skeleton_weight[kinect_hand[h]];
    } else if (out.arm_angle_weight[h] > 0) {
      out.hand[h] = out.wiimote_hand[h];
      out.hand_weight[h] = out.arm_angle_weight[h];
    } else {
      out.hand_weight[h] = 0;
    }
  }
}

void apply_arm_targets(const ArmTargets& arms, IkTargets* ik) {
  ik->sites[kLeftHand] = arms.hand[0];
  ik->sites[kRightHand] = arms.hand[1];
  ik->site_weight[kLeftHand] = arms.hand_weight[0];
  ik->site_weight[kRightHand] = arms.hand_weight[1];
}

}  // namespace forcecap
