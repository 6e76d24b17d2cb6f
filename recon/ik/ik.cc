#include "recon/ik/ik.h"

#include <stdexcept>
#include <string>

#include "recon/ik/fibonacci_ik.h"
#include "recon/ik/footskate_cleanup.h"
#include "recon/ik/gauss_newton_ik.h"
#include "recon/ik/nlopt_ik.h"

namespace forcecap {

IkSolver::IkSolver(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : model_(model),
      options_(options),
      q_(Eigen::VectorXd::Zero(model.nq())),
      q_prev_(Eigen::VectorXd::Zero(model.nq())) {
  switch (options.solver) {
    case IkOptions::kFibonacci:
      fibonacci_ = std::make_unique<FibonacciIk>(model, space, options);
      break;
    case IkOptions::kGaussNewton:
      gauss_newton_ = std::make_unique<GaussNewtonIk>(model, space, options);
      break;
    case IkOptions::kNloptFull:
      nlopt_ = std::make_unique<NloptIk>(model, space, options);
      break;
    default:
      throw std::invalid_argument("IkOptions: unknown solver");
  }
  if (options.footskate_cleanup) {
    cleanup_ = std::make_unique<FootskateCleanup>(model, options.footskate);
  }
  // the neutral pose: upright at the standing height
  q_(model.qpos_index("root") + 2) = model.humanoid().standing_root_height;
  q_(model.qpos_index("root") + 3) = 1.0;
  q_prev_ = q_;
}

IkSolver::~IkSolver() = default;

void IkSolver::reset(const Eigen::VectorXd& q0) {
  if (q0.size() != model_.nq()) {
    throw std::invalid_argument("IkSolver::reset: q0 has size " + std::to_string(q0.size()) +
                                ", the model needs " + std::to_string(model_.nq()));
  }
  q_ = q0;
  q_prev_ = q0;
}

const Eigen::VectorXd& IkSolver::solve(const IkTargets& targets) {
  // the previous solution is both q_prev and the warm start
  q_prev_ = q_;
  if (fibonacci_) fibonacci_->solve(targets, q_prev_, q_);
  if (gauss_newton_) gauss_newton_->solve(targets, q_prev_, q_);
  if (nlopt_) nlopt_->solve(targets, q_prev_, q_);
  if (cleanup_) cleanup_->apply(targets, q_);
  return q_;
}

}  // namespace forcecap
