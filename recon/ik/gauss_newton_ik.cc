#include "recon/ik/gauss_newton_ik.h"

#include <stdexcept>

#include "recon/ik/lm_step.h"

namespace forcecap {

GaussNewtonIk::GaussNewtonIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : objective_(model, space, options.weights), options_(options.gauss_newton) {
  const GaussNewtonOptions& o = options_;
  if (o.iterations < 1 || o.max_retries < 0 || !(o.initial_damping > 0) || !(o.min_damping > 0) ||
      !(o.max_damping >= o.min_damping) || !(o.relative_tolerance >= 0)) {
    throw std::invalid_argument("GaussNewtonOptions: iterations >= 1, max_retries >= 0, "
                                "damping factors positive, min <= max, relative_tolerance >= 0");
  }
  const int n = 6 + space.n_kept();
  const int rows = objective_.residual_size();
  map_ = Eigen::MatrixXd::Zero(model.nv(), n);
  for (int i = 0; i < 6; ++i) map_(objective_.root_dof() + i, i) = 1.0;
  for (std::size_t j = 0; j < objective_.space_dof().size(); ++j) {
    map_.row(objective_.space_dof()[j]).tail(space.n_kept()) =
        space.components.row(static_cast<Eigen::Index>(j));
  }
  jz_ = Eigen::MatrixXd::Zero(rows, n);
  hessian_ = Eigen::MatrixXd::Zero(n, n);
  gradient_ = Eigen::VectorXd::Zero(n);
  lm_.resize(n);
  lm_settings_.max_retries = o.max_retries;
  lm_settings_.min_damping = o.min_damping;
  lm_settings_.max_damping = o.max_damping;
  tangent_ = Eigen::VectorXd::Zero(model.nv());
  trial_ = Eigen::VectorXd::Zero(model.nq());
}

double GaussNewtonIk::solve(const IkTargets& targets, const Eigen::VectorXd& q_prev,
                            Eigen::VectorXd& q) {
  objective_.set_frame(targets, q_prev);
  const BodyModel& model = objective_.model();
  evaluations_ = 1;
  jacobian_evaluations_ = 0;

  // root translation in closed form
  objective_.evaluate(q);
  q.segment<3>(objective_.root_qpos()) += objective_.best_translation();

  double damping = options_.initial_damping;
  double cost = 0;
  for (int iteration = 0; iteration < options_.iterations; ++iteration) {
    cost = objective_.evaluate_with_jacobian(q);
    ++jacobian_evaluations_;
    // normal equations in the solver's coordinates
    jz_.noalias() = objective_.jacobian() * map_;
    hessian_.noalias() = jz_.transpose() * jz_;
    gradient_.noalias() = jz_.transpose() * objective_.residual();
    const double start_cost = cost;
    const bool accepted = lm_step(
        hessian_, gradient_, lm_settings_, lm_, damping, cost,
        [&](const Eigen::VectorXd& step) {
          tangent_.noalias() = map_ * step;
          trial_ = q;
          qpos_integrate(model, trial_, tangent_);
          ++evaluations_;
          return objective_.evaluate(trial_);
        },
        [&] { q = trial_; });
    // converged: the step no longer pays for another Jacobian
    if (!accepted || start_cost - cost <= options_.relative_tolerance * start_cost) break;
  }
  return cost;
}

}  // namespace forcecap
