#include "recon/ik/ik.h"

#include <stdexcept>
#include <string>

#include "recon/ik/fibonacci_ik.h"
#include "recon/ik/footskate_cleanup.h"
#include "recon/ik/gauss_newton_ik.h"
#include "recon/ik/joint_lm_ik.h"
#include "recon/ik/nlopt_ik.h"

namespace forcecap {

IkModel::IkModel(const BodyModel& body, const PoseSpace& space, const IkOptions& options)
    : body_(&body), space_(&space), options_(options) {
  switch (options.solver) {
    case IkOptions::kFibonacci:
      // the solver's objective checks the pose space against the body (IkSolver builds it)
      (void)IkObjective(body, space, options.weights);
      fibonacci_ = std::make_unique<const FibonacciModel>(space, options);
      break;
    case IkOptions::kGaussNewton:
      gauss_newton_ = std::make_unique<const GaussNewtonModel>(body, space, options);
      break;
    case IkOptions::kNloptFull:
      (void)IkObjective(body, space, options.weights);
      nlopt_ = std::make_unique<const NloptModel>(body, options);
      break;
    case IkOptions::kJointLm:
      joint_lm_ = std::make_unique<const JointLmModel>(body, space, options);
      break;
    default:
      throw std::invalid_argument("IkOptions: unknown solver");
  }
  if (options.footskate_cleanup) {
    footskate_ = std::make_unique<const FootskateModel>(body, options.footskate);
  }
  // the neutral pose: upright at the standing height
  neutral_ = Eigen::VectorXd::Zero(body.nq());
  neutral_(body.qpos_index("root") + 2) = body.humanoid().standing_root_height;
  neutral_(body.qpos_index("root") + 3) = 1.0;
}

IkModel::~IkModel() = default;
IkModel::IkModel(IkModel&&) noexcept = default;

IkSolver::IkSolver(const IkModel& model) : q_(model.neutral_pose()), q_prev_(model.neutral_pose()) {
  const BodyModel& body = model.body();
  const PoseSpace& space = model.space();
  const IkOptions& options = model.options();
  if (model.fibonacci() != nullptr) fibonacci_ = std::make_unique<FibonacciIk>(body, space, options);
  if (model.gauss_newton() != nullptr) {
    gauss_newton_ = std::make_unique<GaussNewtonIk>(body, space, options);
  }
  if (model.nlopt() != nullptr) nlopt_ = std::make_unique<NloptIk>(body, space, options);
  if (model.joint_lm() != nullptr) joint_lm_ = std::make_unique<JointLmIk>(body, space, options);
  if (model.footskate() != nullptr) {
    cleanup_ = std::make_unique<FootskateCleanup>(body, *model.footskate());
  }
}

IkSolver::~IkSolver() = default;

void IkSolver::reset(const IkModel& model, const Eigen::VectorXd& q0) {
  if (q0.size() != model.body().nq()) {
    throw std::invalid_argument("IkSolver::reset: q0 has size " + std::to_string(q0.size()) +
                                ", the model needs " + std::to_string(model.body().nq()));
  }
  q_ = q0;
  q_prev_ = q0;
}

const Eigen::VectorXd& IkSolver::solve(const IkModel& model, const IkTargets& targets) {
  // the previous solution is both q_prev and the warm start
  q_prev_ = q_;
  if (fibonacci_) fibonacci_->solve(*model.fibonacci(), targets, q_prev_, q_);
  if (gauss_newton_) gauss_newton_->solve(*model.gauss_newton(), targets, q_prev_, q_);
  if (nlopt_) nlopt_->solve(*model.nlopt(), targets, q_prev_, q_);
  if (joint_lm_) joint_lm_->solve(*model.joint_lm(), targets, q_prev_, q_);
  if (cleanup_) cleanup_->apply(*model.footskate(), targets, q_);
  return q_;
}

}  // namespace forcecap
