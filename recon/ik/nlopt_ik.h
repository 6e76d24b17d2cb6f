// The slow baseline IK: the Eq. 6 objective over the full joint space (root translation, root
// rotation and every hinge, as a tangent-space step x from the warm start: q = q0 (+) x), minimized
// by nlopt's LD_LBFGS with the analytic gradient J^T r and the hinges' joint limits as bounds. The
// gradient treats the root rotation step as additive (first order in the step, which is one frame
// of motion). The nlopt problem is created once; nlopt_optimize allocates its own work arrays on
// each call. Details: docs/ik.md.
#pragma once

#include <Eigen/Core>

#include "recon/ik/ik.h"
#include "recon/ik/ik_objective.h"

namespace forcecap {

// The solver's const part: its options and, per DOF, the joint limits and the hinge's qpos address.
struct NloptModel {
  // Throws std::invalid_argument on bad options.
  NloptModel(const BodyModel& model, const IkOptions& options);

  NloptFullOptions options;
  DofLimits limits;
};

// The solver's state: the nlopt problem, the objective's workspace and the step's bounds.
class NloptIk {
 public:
  // Throws std::invalid_argument on a pose space that does not match the body.
  NloptIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options);
  ~NloptIk();
  NloptIk(const NloptIk&) = delete;
  NloptIk& operator=(const NloptIk&) = delete;

  // Solves one frame: q holds the warm start on entry and the solution on return (size nq);
  // q_prev is the previous frame's pose. Returns the final cost.
  double solve(const NloptModel& nm, const IkTargets& targets, const Eigen::VectorXd& q_prev,
               Eigen::VectorXd& q);

  // Objective evaluations of the last solve.
  int evaluations() const { return evaluations_; }
  const IkObjective& objective() const { return objective_; }

 private:
  static double cost(unsigned n, const double* x, double* grad, void* self);

  IkObjective objective_;
  void* opt_ = nullptr;  // nlopt_opt
  Eigen::VectorXd base_;
  Eigen::VectorXd trial_;
  Eigen::VectorXd x_;
  Eigen::VectorXd lower_;  // per DOF, bounds of the step from the warm start
  Eigen::VectorXd upper_;
  int evaluations_ = 0;
};

}  // namespace forcecap
