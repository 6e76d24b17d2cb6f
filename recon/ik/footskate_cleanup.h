// Footskate cleanup (paper section 6): after the main IK, a small hip-to-foot IK per loaded leg
// moves the six leg hinges (hip x/y/z, knee, ankle x/y) so that the heel and toe sites reach their
// targets, staying close to the main solution's leg angles, within the joint limits:
//   min 0.5 (w_f^2 (|heel - target|^2 + |toe - target|^2) + w_s^2 |theta - theta_main|^2)
//   subject to the joint limits.
// Two solvers of that problem, both with MuJoCo's analytic site Jacobians: box-constrained damped
// least squares (the default; fixed-size, allocates nothing) and nlopt's LD_SLSQP (kept for
// comparison; nlopt_optimize allocates its work arrays on every call). Details: docs/ik.md.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/ik/ik.h"
#include "recon/ik/ik_objective.h"
#include "recon/body/kinematics.h"

namespace forcecap {

// The six leg hinges of one leg (hip x/y/z, knee, ankle x/y) and its heel and toe sites.
struct FootskateLeg {
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  std::array<int, 6> qpos{};
  std::array<int, 6> dof{};
  Vector6 lower = Vector6::Zero();  // joint limits, rad (infinite when unlimited)
  Vector6 upper = Vector6::Zero();
  int heel = 0;
  int toe = 0;
};

// The cleanup's const part: its options and both legs (0 left, 1 right).
struct FootskateModel {
  // Throws std::invalid_argument on bad options or a body without the leg joints.
  FootskateModel(const BodyModel& model, const FootskateOptions& options);

  FootskateOptions options;
  std::array<FootskateLeg, 2> legs{};
};

// The cleanup's state: kinematics, residuals, Jacobians and, for FootskateOptions::kNlopt, one
// nlopt problem per leg, created at construction for one FootskateModel.
class FootskateCleanup {
 public:
  // The body must outlive the cleanup. Throws std::runtime_error when nlopt cannot create a problem.
  FootskateCleanup(const BodyModel& model, const FootskateModel& fm);
  ~FootskateCleanup();
  FootskateCleanup(const FootskateCleanup&) = delete;
  FootskateCleanup& operator=(const FootskateCleanup&) = delete;

  // Moves the legs of the feet marked loaded in targets (whose heel or toe weight is positive)
  // toward their heel and toe targets; q (size nq) is updated in place. Allocates nothing with
  // FootskateOptions::kDampedLeastSquares.
  void apply(const FootskateModel& fm, const IkTargets& targets, Eigen::VectorXd& q);

  // Largest heel/toe distance to its target over the pinned feet after the last apply, m (0 when
  // no foot was pinned).
  double max_error() const { return max_error_; }
  // Kinematics passes (cost evaluations) of the last apply, both legs.
  int evaluations() const { return evaluations_; }

 private:
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  using Matrix6 = Eigen::Matrix<double, 6, 6>;
  using Residual = Eigen::Matrix<double, 12, 1>;
  using LegJacobian = Eigen::Matrix<double, 12, 6>;

  // The residual r = [w_f (heel - target); w_f (toe - target); w_s (x - start)] at leg angles x,
  // and with jac its Jacobian; returns the cost 0.5 |r|^2.
  double evaluate(const FootskateModel& fm, const FootskateLeg& leg, const Vector6& x, Residual& r,
                  LegJacobian* jac);
  void solve_damped(const FootskateModel& fm, const FootskateLeg& leg, Vector6& x);
  void solve_nlopt(const FootskateModel& fm, int side, Vector6& x);
  static double nlopt_cost(unsigned n, const double* x, double* grad, void* self);

  const BodyModel& model_;
  BodyData data_;
  std::array<void*, 2> opt_{};  // nlopt_opt per leg (kNlopt only)
  Eigen::VectorXd q_;
  Jacobian3 heel_jac_;
  Jacobian3 toe_jac_;
  // the model and leg of the nlopt solve in progress
  const FootskateModel* fm_ = nullptr;
  const FootskateLeg* leg_ = nullptr;
  Vector6 start_ = Vector6::Zero();
  Eigen::Vector3d heel_target_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d toe_target_ = Eigen::Vector3d::Zero();
  Residual residual_ = Residual::Zero();
  Residual trial_residual_ = Residual::Zero();
  LegJacobian jac_ = LegJacobian::Zero();
  LegJacobian trial_jac_ = LegJacobian::Zero();
  double max_error_ = 0;
  int evaluations_ = 0;
};

}  // namespace forcecap
