// forcecap's board-only pose (not the paper's; docs/arms.md, "Board-only pose"). With no hand
// source nothing observes the arms, and the Eq. 6 objective alone let the arms and the trunk go
// wherever the COM target pulled them: on real quiet standing the trunk bent hard and an arm flung
// out. The board-only pose is a stance prior on the IK (recon/ik/ik_objective.h, StancePrior)
// toward a relaxed standing pose: the arms hang at the sides, the trunk and the neck stay straight
// on the pelvis, and the hips and knees keep their standing angles weakly, so the trunk bends only
// when the forces ask for it. The joint LM's pose-space prior shares
// the COM's motion between the leg hinges and the ankles as its examples do (on the rig's slow lean
// the ankles carried about two thirds of it), so the ankle pitch hinges get an inverted-pendulum
// rest of their own, frame by frame (AnkleLeanModel): the last pose turned about its ankles by the
// change of lean the COM target asks for. A standing body sways and leans at the ankles; the
// hips and knees keep their posture (measured, and why freeing the ankles in the pose-space prior
// was not kept: docs/arms.md, "The ankle lean").
//
// The arms-down calibration stance (PipelineOptions::CalibrationStance::kArmsDown) uses the same
// hanging arms with straight elbows.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/body/kinematics.h"
#include "recon/ik/ik_objective.h"

namespace forcecap {

// Options of the board-only pose. The weights are the stance prior's, 1/rad: a hinge's deviation
// of 1 / weight rad costs as much as 1 cm of COM error (IkWeights::com = 100 1/m). They must hold
// against the joint LM's pose-space prior, whose spread off the kept components is 0.02 rad; chosen
// on scenarios/train (docs/arms.md, "No hand source: the board-only pose").
struct BoardOnlyPoseOptions {
  bool enabled = true;  // false: no stance prior (the arms and trunk follow Eq. 6 and the pose space)
  double trunk_weight = 30.0;  // lumbar, thoracic and neck hinges
  double arm_weight = 30.0;    // shoulder and elbow hinges
  double hip_weight = 3.0;     // hip hinges
  double knee_weight = 3.0;    // knee hinges
  // ankle pitch hinges (ankle_y) toward AnkleLeanModel's rest of this frame (0: the ankles free of
  // the stance prior, the behaviour before the ankle lean)
  double ankle_weight = 20.0;
  // the hanging arms: shoulders abducted so the hands clear the thighs, elbows a little flexed as a
  // relaxed arm hangs, rad
  double shoulder_abduction_rad = 0.1;
  double elbow_flexion_rad = 0.2;
};

// Sets the arm hinges of pose q (size nq) to the hanging arms: both shoulders abducted by
// shoulder_abduction_rad (no flexion or rotation), both elbows flexed by elbow_flexion_rad; the
// other entries are left as they are. Throws std::invalid_argument on a wrong size.
void set_hanging_arms(const BodyModel& body, double shoulder_abduction_rad, double elbow_flexion_rad,
                      Eigen::VectorXd& q);

// The stance prior of the board-only pose: rest is upright (every hinge 0, root at the origin)
// with the hanging arms, each hinge weighted by its group's weight, the ankle pitch hinges by
// ankle_weight (their rest is AnkleLeanModel's, set per frame), the ankles' roll and the root 0.
// Throws std::invalid_argument on a negative or non-finite option.
StancePrior board_only_stance(const BodyModel& body, const BoardOnlyPoseOptions& options);

// forcecap's inverted-pendulum target for the ankles of the board-only pose. The lean of a pose is
// phi = atan(forward offset of the COM of the body above the ankles (the feet excluded: they stay
// flat on the board) from the midpoint of the ankle joint centres / its height above it), forward
// along the feet (heel to toe); turning the body above the ankles rigidly by alpha (the ankles
// dorsiflexed by alpha) changes phi by alpha. With the feet fixed, moving the whole-body COM by d
// moves that of the body above the ankles by d M / (M - m_feet).
class AnkleLeanModel {
 public:
  // Throws std::invalid_argument when the body lacks a site or body the lean needs.
  explicit AnkleLeanModel(const BodyModel& body);

  // phi of pose q, rad; data is set to q.
  double lean(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q) const;

  // Sets the ankle pitch entries of rest (size nq) to those of q turned about its ankles by the
  // change of lean that takes q's whole-body COM to com_target: each ankle_y of q minus
  // (phi(target) - phi(q)), the change clamped to +-max_change_rad (dorsiflexion is -ankle_y).
  // The other entries are left as they are; data is set to q. Allocates nothing.
  void set_rest(const BodyModel& body, BodyData& data, const Eigen::VectorXd& q,
                const Eigen::Vector3d& com_target, Eigen::VectorXd& rest) const;

  // the largest change of lean per frame, rad: 0.05 rad in 10 ms is far beyond a standing body's
  // sway, so a jump of the COM target (after a reporting gap) does not fling the ankles
  static constexpr double max_change_rad = 0.05;

 private:
  // phi of the above-ankle COM moved by shift (whole-body COM displacement), data set already
  double lean_of(const BodyModel& body, const BodyData& data, const Eigen::Vector3d& shift) const;

  std::array<int, 2> ankle_qpos_{};  // lankle_y, rankle_y
  std::array<int, 2> ankle_site_{};  // kin_lfoot, kin_rfoot: the ankle joint centres
  std::array<int, 4> foot_site_{};   // lheel, ltoe, rheel, rtoe
  std::array<int, 2> foot_body_{};   // lfoot, rfoot
  double feet_mass_ = 0;             // kg
};

}  // namespace forcecap
