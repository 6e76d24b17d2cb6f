// forcecap's IK solver (not the paper's): a few Levenberg-Marquardt iterations over every joint
// (root 6 + every hinge) on the Eq. 6 objective plus the pose space read as a Gaussian prior,
// inside the hinges' joint limits, warm-started from the previous frame; optionally (off by
// default) a coarse pose first by Levenberg-Marquardt in the PCA coordinates
// (recon/ik/gauss_newton_ik.h). Details: docs/ik.md, "Joint-space Levenberg-Marquardt".
//
// The prior is the Gaussian the PCA fits to its examples: covariance C diag(variance) C^T on the
// kept components plus sigma_perp^2 (I - C C^T) on the discarded directions, sigma_perp^2 the
// mean variance of the discarded components (probabilistic PCA's estimate), floored at
// min_sigma_perp; a kept component's variance is floored at sigma_perp^2. Its cost,
// 0.5 prior_weight^2 (theta - mean)^T Sigma^-1 (theta - mean), is quadratic with a constant
// Hessian, so it enters the normal equations exactly. The joint limits are a box on the step:
// a step that leaves the box is clamped there and the rest re-solved with the clamped hinges held.
#pragma once

#include <Eigen/Core>

#include "recon/ik/gauss_newton_ik.h"
#include "recon/ik/ik.h"
#include "recon/ik/ik_objective.h"

namespace forcecap {

// The solver's const part: options, the coarse stage's model, the prior and the box.
struct JointLmModel {
  // Throws std::invalid_argument on bad options or a pose space that does not match the body.
  JointLmModel(const BodyModel& model, const PoseSpace& space, const IkOptions& options);

  JointLmOptions options;
  GaussNewtonModel coarse;      // the PCA-space stage (its iterations: options.coarse_iterations)
  Eigen::MatrixXd precision;    // nv x nv: prior_weight^2 Sigma^-1 on the pose-space hinge DOFs
  DofLimits limits;             // per DOF; a DOF outside the body has an empty box and stays fixed
  double sigma_perp = 0;        // rad: the prior's standard deviation off the kept components
};

// The solver's state, sized at construction. solve allocates nothing.
class JointLmIk {
 public:
  JointLmIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options);

  // Solves one frame: q holds the warm start on entry and the solution on return (size nq);
  // q_prev is the previous frame's pose. Returns the final cost (objective plus prior).
  double solve(const JointLmModel& jm, const IkTargets& targets, const Eigen::VectorXd& q_prev,
               Eigen::VectorXd& q);

  // The prior's cost at pose q (0.5 prior_weight^2 Mahalanobis^2 over the pose-space hinges).
  double prior_cost(const JointLmModel& jm, const Eigen::VectorXd& q);
  // Objective plus prior at q (no Jacobian).
  double total_cost(const JointLmModel& jm, const Eigen::VectorXd& q);

  // Evaluations of the last solve, both stages: without and with Jacobian.
  int evaluations() const { return evaluations_; }
  int jacobian_evaluations() const { return jacobian_evaluations_; }
  const IkObjective& objective() const { return objective_; }

 private:
  // the box-constrained damped step into step_; returns false when no factorization succeeded
  bool box_step(double damping);
  // hinge deviation from the mean, DOF-indexed, into deviation_
  void deviation(const Eigen::VectorXd& q);

  GaussNewtonIk coarse_;
  IkObjective objective_;
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd gradient_;
  Eigen::MatrixXd system_;      // the reduced damped system, overwritten by its Cholesky factor
  Eigen::VectorXd rhs_;
  Eigen::VectorXd step_;
  Eigen::VectorXd step_lower_;  // bounds of this frame's step
  Eigen::VectorXd step_upper_;
  Eigen::VectorXi free_;        // indices of the free DOFs of the reduced system
  Eigen::VectorXi held_;        // 1 for a DOF held at a bound in this trial
  Eigen::VectorXd deviation_;   // nv: hinge minus mean on the pose-space DOFs, 0 elsewhere
  Eigen::VectorXd prior_grad_;
  Eigen::VectorXd trial_;
  int evaluations_ = 0;
  int jacobian_evaluations_ = 0;
};

}  // namespace forcecap
