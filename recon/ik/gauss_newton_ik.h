// Levenberg-Marquardt IK on the Eq. 6 objective in the paper's coordinates: root translation and
// rotation (6 tangent coordinates) plus the PCA coefficients z. The Jacobian in these coordinates
// is J_q M, with M = [identity on the root DOFs; the PCA basis on the hinge DOFs] and J_q the
// objective's tangent-space Jacobian (MuJoCo's analytic Jacobians). Warm-started from the previous
// frame after the closed-form root translation; the Marquardt damping (lambda diag(J^T J)) falls
// by 3 on an accepted step and rises by 4 on a rejected one. Details: docs/ik.md.
#pragma once

#include <Eigen/Core>

#include "recon/ik/ik.h"
#include "recon/ik/ik_objective.h"
#include "recon/ik/lm_step.h"

namespace forcecap {

// The solver's const part: its options, the map from its coordinates to the tangent space and
// the damping settings.
struct GaussNewtonModel {
  // Throws std::invalid_argument on bad options or a pose space that does not match the body.
  GaussNewtonModel(const BodyModel& model, const PoseSpace& space, const IkOptions& options);

  GaussNewtonOptions options;
  Eigen::MatrixXd map;  // nv x (6 + k): tangent step from a step in the solver's coordinates
  LmSettings lm;        // max_retries, min_damping, max_damping of the options
  // M^T D M, D the objective's regularizer_gram(): the regularizer rows' (previous frame, mean,
  // stance prior) part of the normal matrix J_z^T J_z, the same every frame; (6 + k) x (6 + k)
  Eigen::MatrixXd regularizer_hessian;
};

// The solver's state: the objective's workspace and the normal equations, sized at construction.
class GaussNewtonIk {
 public:
  GaussNewtonIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options);

  // Solves one frame: q holds the warm start on entry and the solution on return (size nq);
  // q_prev is the previous frame's pose. Returns the final cost. Allocates nothing.
  double solve(const GaussNewtonModel& gn, const IkTargets& targets, const Eigen::VectorXd& q_prev,
               Eigen::VectorXd& q);

  // Cost evaluations without and with Jacobian of the last solve.
  int evaluations() const { return evaluations_; }
  int jacobian_evaluations() const { return jacobian_evaluations_; }
  const IkObjective& objective() const { return objective_; }

 private:
  IkObjective objective_;
  Eigen::MatrixXd jz_;  // the dense rows of J_z (IkObjective::kPreviousRow x (6 + k))
  Eigen::MatrixXd jh_;  // the dense rows' columns of the pose space's hinges, in its order
  Eigen::VectorXd regularizer_gradient_;  // J^T r over the regularizer rows, size nv
  Eigen::MatrixXd hessian_;
  Eigen::VectorXd gradient_;
  LmWorkspace lm_;
  Eigen::VectorXd tangent_;
  Eigen::VectorXd trial_;
  Eigen::VectorXd hinges_;  // scratch of the warm start's projection
  Eigen::VectorXd z_;
  int evaluations_ = 0;
  int jacobian_evaluations_ = 0;
};

}  // namespace forcecap
