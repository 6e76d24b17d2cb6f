// The arm stage (paper section 5): per-frame arm targets for the IK from three hand or arm sources,
// each in its own file:
//   Move     recon/arms/move.h     hand sphere positions become hand targets of weight 1
//   Wiimote  recon/arms/wiimote.h  IMU -> arm joint angles (baseline + trained net) -> hands by FK
//   Kinect   recon/arms/kinect.h   confident skeleton joints are targets, lost ones weight 0
// and the fusion of their hands into the one hand target the IK consumes. The const part
// (options, nets, indices) is ArmModel (recon/arms/arm_model.h); ArmTracker is the mutable state,
// and both reset and step take the model. Details, defaults and measurements: docs/arms.md.
//
//   ArmModel model(body, options, &nets);   // const: body, options, trained nets, indices
//   ArmTracker arms(model);                 // state, sized once for that model
//   arms.reset(model, q0);
//   for each frame: const ArmTargets& a = arms.step(model, input); apply_arm_targets(a, &ik_targets);
#pragma once

#include <Eigen/Core>

#include "recon/arms/arm_model.h"
#include "recon/arms/kinect.h"
#include "recon/arms/move.h"
#include "recon/arms/wiimote.h"
#include "recon/ik/ik_objective.h"

namespace forcecap {

// The streaming arm stage's state, sized at construction for one ArmModel; it keeps no reference to
// the model, which every call takes (the one it was sized for).
class ArmTracker {
 public:
  explicit ArmTracker(const ArmModel& model);

  // Starts from a pose (size nq): the arm angles and the baseline's hand orientations are the
  // pose's, the Move history is cleared. Throws std::invalid_argument on a wrong size.
  void reset(const ArmModel& model, const Eigen::VectorXd& qpos);
  // Takes one frame's inputs, returns its targets: Move, Wiimote, Kinect, then the fusion.
  // Allocates nothing.
  const ArmTargets& step(const ArmModel& model, const ArmFrameInput& input);
  // The targets of the last step.
  const ArmTargets& targets() const { return out_; }

 private:
  Eigen::VectorXd body_pose_;  // the trunk of the Wiimote kinematics
  MoveState move_;
  WiimoteState wiimote_;
  ArmTargets out_;
};

// The fused hand targets: Move when valid, else the Kinect hand when confident, else the Wiimote
// forward kinematics; weight 0 when no source has the hand. Reads and writes out.
void fuse_hands(ArmTargets& out);

// Writes the fused hand targets and weights into the IK targets (kLeftHand, kRightHand); the other
// entries are left as they are. IkTargets carries no elbow, shoulder or joint-angle terms: the
// Kinect elbows and shoulders stay in ArmTargets, and the Wiimote angles reach the IK through
// their forward-kinematics hands.
void apply_arm_targets(const ArmTargets& arms, IkTargets* ik);

}  // namespace forcecap
