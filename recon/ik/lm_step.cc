#include "recon/ik/lm_step.h"

#include <Eigen/Cholesky>

namespace forcecap {

bool lm_damped_solve(const Eigen::MatrixXd& hessian, const Eigen::VectorXd& gradient,
                     double damping, LmWorkspace& workspace) {
  workspace.system = hessian;
  workspace.system.diagonal().array() += damping * (hessian.diagonal().array() + 1e-9);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(workspace.system);
  workspace.step = -gradient;
  llt.solveInPlace(workspace.step);
  return llt.info() == Eigen::Success;
}

}  // namespace forcecap
