// The objective of the reconstruction's inverse kinematics (paper section 6, Eq. 6), shared by every
// IK solver: weighted residuals of the COM position, the linear momentum, the angular momentum
// about the COM and the end-effector positions, plus two small regularizers (toward the previous
// frame and toward the PCA mean) and, when set, forcecap's stance prior toward a rest pose. Details
// and default weights: docs/ik.md.
//
// Momenta depend on the pose q, the previous pose q_prev and the frame step h through
// qvel = qpos_difference(q, q_prev) / h. The Jacobian is taken in the tangent space (nv columns,
// a perturbation dv moves q to qpos_integrate(q, dv)). Documented approximations in the Jacobian:
// the momentum rows are A(q) / h (the dependence of the centroidal momentum matrix A on q and the
// Jacobian of the quaternion difference are neglected; both errors are of the order of the
// frame-to-frame displacement), and the previous-frame rows are the identity (exact for hinges and
// the root translation, first order in the relative rotation for the root orientation).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>

#include "recon/body/kinematics.h"
#include "recon/ik/pose_space.h"

namespace forcecap {

// End effectors of Eq. 6, in residual order.
enum IkSite : int { kLeftHand = 0, kRightHand, kLeftHeel, kLeftToe, kRightHeel, kRightToe };
inline constexpr int kIkSiteCount = 6;
// The humanoid site of each IkSite (recon/body/humanoid.h).
inline constexpr std::array<const char*, kIkSiteCount> kIkSiteNames = {
    "lhand_move", "rhand_move", "lheel", "ltoe", "rheel", "rtoe"};

// Per DOF of a body: the joint limits of the full-joint-space solvers (nlopt_full, joint LM).
struct DofLimits {
  Eigen::VectorXd lower;    // absolute limits: infinite when unlimited (the root), both 0 for a DOF
  Eigen::VectorXd upper;    // outside the body, which stays fixed
  Eigen::VectorXi dof_qpos; // qpos address of each hinge DOF, -1 for the other DOFs
};
// The limits of the body's DOFs (hinges from the mjModel's ranges).
DofLimits dof_limits(const BodyModel& model);
// Bounds of a tangent step from pose q: a hinge's limits relative to q (one already outside may
// only move back), the other DOFs' absolute limits. Allocates nothing.
void step_bounds(const DofLimits& limits, const Eigen::Ref<const Eigen::VectorXd>& q,
                 Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper);

// Per-frame targets of Eq. 6, world frame, SI units.
struct IkTargets {
  double dt = 1.0 / 60.0;  // frame step h, s (momenta are differences to the previous pose over h)
  Eigen::Vector3d com = Eigen::Vector3d::Zero();               // m
  Eigen::Vector3d linear_momentum = Eigen::Vector3d::Zero();   // kg m/s
  Eigen::Vector3d angular_momentum = Eigen::Vector3d::Zero();  // about the COM, kg m^2/s
  // m, in IkSite order; zeros until set (an Eigen vector's own default leaves its values unset)
  static_assert(kIkSiteCount == 6, "one Zero() below per site");
  std::array<Eigen::Vector3d, kIkSiteCount> sites = {Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                     Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(),
                                                     Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  // Multipliers of the option weights for this frame; 0 disables a term (a hand without valid
  // tracking, an airborne foot, the "without angular momentum" ablation).
  double com_weight = 1.0;
  double linear_momentum_weight = 1.0;
  double angular_momentum_weight = 1.0;
  std::array<double, kIkSiteCount> site_weight = {1, 1, 1, 1, 1, 1};
  // Feet carrying load this frame (left, right): the footskate cleanup pins only these.
  std::array<bool, 2> foot_loaded = {true, true};
  // This frame's rest pose of the stance prior (size nq), replacing StancePrior::rest; null: the
  // prior's own. The board-only pose's ankle lean moves the ankles' rest frame by frame
  // (recon/arms/board_only.h). Must outlive the solve it is given to.
  const Eigen::VectorXd* stance_rest = nullptr;
};

// forcecap's stance prior (not the paper's; docs/ik.md, "Stance prior"): one row per DOF,
// weight(i) * (q - rest) on hinge DOF i, so a hinge costs 0.5 (weight * deviation)^2. It holds a
// body near a rest pose where the targets do not say otherwise: the board-only pose
// (PipelineOptions::BoardOnlyPose) hangs the arms and keeps the trunk upright with it. Its
// Jacobian is the weighted identity, exact. Off (no rows) while rest is empty.
struct StancePrior {
  Eigen::VectorXd rest;    // qpos of the rest pose, size nq; empty: off
  Eigen::VectorXd weight;  // per DOF, size nv, finite and >= 0, 1/rad; 0 on every non-hinge DOF
};

// Term weights of the objective. A residual row is weight * (model value - target), so a weight is
// the inverse of the error that costs one unit. Defaults: 1 cm of COM, 1 cm of foot, 2 cm of hand,
// 20 kg m/s of linear momentum (about 1 cm of COM displacement per 60 Hz frame at 70 kg), 10 kg m^2/s
// of angular momentum, 20 rad of change from the previous frame and 0.33 rad per hinge from the PCA
// mean each cost one unit.
//
// The angular momentum term saturates: with r = angular_momentum * |L(q) - L| and
// c = angular_momentum * angular_momentum_saturation it costs 0.5 c^2 log(1 + r^2 / c^2) (a Cauchy
// loss) instead of 0.5 r^2. Errors well under the saturation cost as before; a target far beyond
// it (Eq. 3's integral drifts by several kg m^2/s during a one-leg stance, while a standing body
// carries under 1.5) stops pulling the pose, which could only follow it by moving every frame.
// Infinity gives the plain quadratic.
struct IkWeights {
  double com = 100.0;              // 1/m
  double linear_momentum = 0.05;   // 1/(kg m/s)
  // 1/(kg m^2/s); low because Eq. 3's integral drifts (the choice: docs/ik.md)
  double angular_momentum = 0.1;
  double angular_momentum_saturation = 1.0;  // kg m^2/s
  double hand = 50.0;              // 1/m
  double foot = 100.0;             // 1/m
  double previous = 0.05;          // 1/rad, 1/m for the root translation
  // 1/rad, on the pose space's hinges: the pose prior toward the PCA mean; strong enough that a
  // squat is not reached by arching the trunk (the choice: docs/ik.md)
  double mean = 3.0;
  // forcecap's stance prior; off by default
  StancePrior stance;
};

// The Eq. 6 objective for one body and pose space. Holds every buffer, sized at construction;
// set_frame, evaluate and evaluate_with_jacobian allocate nothing.
class IkObjective {
 public:
  // Row blocks of the residual vector.
  static constexpr int kComRow = 0;
  static constexpr int kLinearMomentumRow = 3;
  static constexpr int kAngularMomentumRow = 6;
  static constexpr int kSiteRow = 9;
  static constexpr int kPreviousRow = kSiteRow + 3 * kIkSiteCount;
  // then nv previous-frame rows, the pose space's mean rows, and with a stance prior nv stance
  // rows from stance_row()

  // Throws std::invalid_argument when a pose-space joint is not a hinge of the model, a weight
  // is negative or non-finite, or a stance prior has the wrong sizes or weighs a non-hinge DOF.
  IkObjective(const BodyModel& model, const PoseSpace& space, const IkWeights& weights);

  // Sets the frame: targets and the previous pose (size nq). Throws std::invalid_argument on a
  // non-positive dt or a wrong size.
  void set_frame(const IkTargets& targets, const Eigen::Ref<const Eigen::VectorXd>& q_prev);

  // Residual r(q) and cost 0.5 |r|^2 (returned). The angular momentum rows carry the saturated
  // residual: the weighted error scaled so that half its squared norm is the Cauchy cost.
  double evaluate(const Eigen::Ref<const Eigen::VectorXd>& q);
  // Same, then the Jacobian dr/dq in the tangent space (residual_size() x nv). The saturated
  // angular momentum rows are reweighted least squares, s dr with s the residual's scale (the
  // derivative of s is dropped): J^T r then points along the loss's gradient, times
  // s^2 (1 + r^2 / c^2) > 0.
  double evaluate_with_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q);
  // The Jacobian of evaluate_with_jacobian at the pose of the last evaluation (evaluate,
  // evaluate_with_jacobian or translate_last_evaluation) without repeating its kinematics: a
  // solver whose accepted trial was its last evaluation takes the Jacobian there at the price of
  // the Jacobian alone. Bit for bit what evaluate_with_jacobian at that pose gives. Throws
  // std::logic_error when nothing was evaluated since set_frame.
  void jacobian_at_last_evaluation();
  // Moves the root of the last evaluated pose by d (world, m) without kinematics: the residual and
  // the returned cost become those of that pose translated by d (exact, as for best_translation;
  // equal to cost_translated(d)). The Jacobian does not depend on the root translation (every
  // row is a relative position, a momentum about the COM or a regularizer), so
  // jacobian_at_last_evaluation stays valid for the translated pose; data() keeps the kinematics
  // of the untranslated one. Throws std::logic_error when nothing was evaluated since set_frame.
  double translate_last_evaluation(const Eigen::Vector3d& d);
  // Per DOF, the squared Jacobian entries of the regularizer rows (previous frame, PCA mean and
  // stance prior) summed: their part of J^T J, which is diagonal (each row is one DOF times its
  // weight) and set by the weights alone, so a solver can form it once. Size nv.
  Eigen::VectorXd regularizer_gram() const;

  // Root translation d (world, m) minimizing the cost of the last evaluated pose shifted by d. Every
  // term is affine in the root translation (COM and sites shift by d, the linear momentum by
  // m d / h, the previous-frame translation rows by d, the rest not at all), so d is exact.
  Eigen::Vector3d best_translation() const;
  // Cost of the last evaluated pose with its root translated by d, without kinematics (the
  // angular momentum rows do not depend on d).
  double cost_translated(const Eigen::Vector3d& d) const;

  // The weighted residual of the last evaluation.
  const Eigen::VectorXd& residual() const { return residual_; }
  // Its Jacobian (valid after evaluate_with_jacobian), row-major, residual_size() x nv.
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& jacobian() const {
    return jacobian_;
  }
  int residual_size() const { return static_cast<int>(residual_.size()); }
  // First stance row (DOF i's row is stance_row() + i), or -1 without a stance prior.
  int stance_row() const { return stance_row_; }

  // qpos and DOF addresses of the pose space's joints, in its column order.
  const std::vector<int>& space_qpos() const { return space_qpos_; }
  const std::vector<int>& space_dof() const { return space_dof_; }
  // qpos and DOF address of the root (free joint).
  int root_qpos() const { return root_qpos_; }
  int root_dof() const { return root_dof_; }

  const BodyModel& model() const { return model_; }
  const PoseSpace& space() const { return space_; }
  const IkWeights& weights() const { return weights_; }
  const IkTargets& targets() const { return targets_; }
  const Eigen::VectorXd& previous() const { return q_prev_; }
  // Kinematic state of the last evaluation.
  BodyData& data() { return data_; }

 private:
  void fill_residual(const Eigen::Ref<const Eigen::VectorXd>& q);

  const BodyModel& model_;
  const PoseSpace& space_;
  IkWeights weights_;
  BodyData data_;
  IkTargets targets_;
  Eigen::VectorXd q_prev_;
  Eigen::VectorXd qvel_;
  std::array<int, kIkSiteCount> site_ids_{};
  std::vector<int> space_qpos_;
  std::vector<int> space_dof_;
  int root_qpos_ = 0;
  int root_dof_ = 0;
  int mean_row_ = 0;
  int stance_row_ = -1;
  std::vector<int> stance_qpos_;  // per DOF: the hinge's qpos address, -1 for the other DOFs
  // per row: weight, unweighted error, translation gain (0 when the row ignores the translation)
  Eigen::VectorXd row_weight_;
  Eigen::VectorXd error_;
  Eigen::VectorXd shift_gain_;
  std::vector<int> shift_axis_;
  Eigen::VectorXd residual_;
  // scale of the saturated angular momentum rows at the last evaluation
  double angular_scale_ = 1.0;
  // whether residual_ and data_ hold an evaluation of this frame
  bool evaluated_ = false;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> jacobian_;
  Jacobian3 jac3_;
  Jacobian6 centroidal_;
};

}  // namespace forcecap
