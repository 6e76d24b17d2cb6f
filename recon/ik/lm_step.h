// One Levenberg-Marquardt step with Marquardt's damping, shared by the Gauss-Newton IK
// (recon/ik/gauss_newton_ik.cc) and the camera-only skeleton fit (recon/arms/kinect_alone.cc).
//
// Given the Gauss-Newton normal equations H = J^T J (plus any regularizer) and g = J^T r at the
// current point, the step solves (H + lambda (diag(H) + 1e-9)) d = -g by Cholesky, asks the caller
// for the cost at the point moved by d, and accepts it when the cost drops; a rejected trial raises
// lambda by 4 and tries again, up to max_retries times, an accepted one lowers lambda by 3.
//
// The footskate cleanup's leg solver (recon/ik/footskate_cleanup.cc, solve_damped) is a different
// algorithm and does not use this step: it solves a box-constrained quadratic (the joint limits)
// instead of a linear system, floors the diagonal relative to its largest entry, makes one trial
// per Jacobian and updates lambda by Nielsen's rule from the gain ratio. Details: docs/ik.md.
#pragma once

#include <algorithm>
#include <limits>

#include <Eigen/Core>

namespace forcecap {

// Damping bounds and retry count of lm_step.
struct LmSettings {
  int max_retries = 4;          // damping increases after the first trial before giving up
  double min_damping = 1e-7;    // floor of lambda after an accepted step
  // ceiling of lambda after a rejected step (infinity = unbounded)
  double max_damping = std::numeric_limits<double>::infinity();
  // reject a trial whose Cholesky factorization failed even when its cost dropped
  bool require_factorization = false;
};

// Buffers of lm_step, sized once: n is the number of unknowns.
struct LmWorkspace {
  LmWorkspace() = default;
  explicit LmWorkspace(int n) { resize(n); }
  void resize(int n) {
    system = Eigen::MatrixXd::Zero(n, n);
    step = Eigen::VectorXd::Zero(n);
  }
  Eigen::MatrixXd system;  // the damped normal matrix, overwritten by its Cholesky factor
  Eigen::VectorXd step;    // the step d of the last trial
};

// Solves (H + damping (diag(H) + 1e-9)) step = -gradient into workspace.step; returns whether the
// Cholesky factorization succeeded. Allocates nothing.
bool lm_damped_solve(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& gradient,
                     double damping, LmWorkspace& workspace);

// The damping loop. trial(step) returns the cost at the current point moved by step (it may keep
// that point); accept() is called once when a trial is accepted, and should make the trial point
// the current one. cost (in: at the current point; out: at the accepted point) and damping are
// updated. Returns whether a step was accepted. Allocates nothing itself.
template <typename Trial, typename Accept>
bool lm_step(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& gradient,
             const LmSettings& settings, LmWorkspace& workspace, double& damping, double& cost,
             Trial&& trial, Accept&& accept) {
  for (int retry = 0; retry <= settings.max_retries; ++retry) {
    const bool factorized = lm_damped_solve(hessian, gradient, damping, workspace);
    const double trial_cost = trial(static_cast<const Eigen::VectorXd&>(workspace.step));
    if ((factorized || !settings.require_factorization) && trial_cost < cost) {
      accept();
      cost = trial_cost;
      damping = std::max(damping / 3.0, settings.min_damping);
      return true;
    }
    damping = std::min(damping * 4.0, settings.max_damping);
  }
  return false;
}

}  // namespace forcecap
