#include "recon/ik/gauss_newton_ik.h"

#include <stdexcept>
#include <vector>

#include "recon/ik/lm_step.h"

namespace forcecap {

GaussNewtonModel::GaussNewtonModel(const BodyModel& model, const PoseSpace& space,
                                   const IkOptions& ik_options)
    : options(ik_options.gauss_newton) {
  const GaussNewtonOptions& o = options;
  if (o.iterations < 1 || o.max_retries < 0 || !(o.initial_damping > 0) || !(o.min_damping > 0) ||
      !(o.max_damping >= o.min_damping) || !(o.relative_tolerance >= 0)) {
    throw std::invalid_argument("GaussNewtonOptions: iterations >= 1, max_retries >= 0, "
                                "damping factors positive, min <= max, relative_tolerance >= 0");
  }
  // the objective checks the pose space against the body and gives the DOF addresses
  const IkObjective objective(model, space, ik_options.weights);
  const int n = 6 + space.n_kept();
  map = Eigen::MatrixXd::Zero(model.nv(), n);
  for (int i = 0; i < 6; ++i) map(objective.root_dof() + i, i) = 1.0;
  for (std::size_t j = 0; j < objective.space_dof().size(); ++j) {
    map.row(objective.space_dof()[j]).tail(space.n_kept()) =
        space.components.row(static_cast<Eigen::Index>(j));
  }
  // the regularizer rows' part of J_z^T J_z, the same every frame
  regularizer_hessian = map.transpose() * objective.regularizer_gram().asDiagonal() * map;
  lm.max_retries = o.max_retries;
  lm.min_damping = o.min_damping;
  lm.max_damping = o.max_damping;
}

GaussNewtonIk::GaussNewtonIk(const BodyModel& model, const PoseSpace& space,
                             const IkOptions& options)
    : objective_(model, space, options.weights) {
  const int n = 6 + space.n_kept();
  jz_ = Eigen::MatrixXd::Zero(IkObjective::kPreviousRow, n);
  jh_ = Eigen::MatrixXd::Zero(IkObjective::kPreviousRow, space.n_dof());
  regularizer_gradient_ = Eigen::VectorXd::Zero(model.nv());
  hessian_ = Eigen::MatrixXd::Zero(n, n);
  gradient_ = Eigen::VectorXd::Zero(n);
  lm_.resize(n);
  tangent_ = Eigen::VectorXd::Zero(model.nv());
  trial_ = Eigen::VectorXd::Zero(model.nq());
  hinges_ = Eigen::VectorXd::Zero(space.n_dof());
  z_ = Eigen::VectorXd::Zero(space.n_kept());
}

double GaussNewtonIk::solve(const GaussNewtonModel& gn, const IkTargets& targets,
                            const Eigen::VectorXd& q_prev, Eigen::VectorXd& q) {
  const GaussNewtonOptions& options = gn.options;
  objective_.set_frame(targets, q_prev);
  const BodyModel& model = objective_.model();
  evaluations_ = 1;
  jacobian_evaluations_ = 0;

  if (options.project_warm_start) {
    project_pose_onto_space(objective_.space(), objective_.space_qpos(), q, hinges_, z_);
  }
  // root translation in closed form; the residual follows it without kinematics and the Jacobian
  // does not depend on it, so the first iteration needs no second kinematics pass
  objective_.evaluate(q);
  const Eigen::Vector3d shift = objective_.best_translation();
  q.segment<3>(objective_.root_qpos()) += shift;
  double cost = objective_.translate_last_evaluation(shift);

  const int dense_rows = IkObjective::kPreviousRow;
  const std::vector<int>& space_dof = objective_.space_dof();
  const auto& jacobian = objective_.jacobian();
  const Eigen::VectorXd& residual = objective_.residual();
  double damping = options.initial_damping;
  for (int iteration = 0; iteration < options.iterations; ++iteration) {
    // the last evaluation is the current pose: the translated warm start, then the accepted trial
    objective_.jacobian_at_last_evaluation();
    ++jacobian_evaluations_;
    // normal equations in the solver's coordinates: the 27 dense rows (COM, momenta, sites), plus
    // the regularizer rows, whose Jacobian is one weighted entry per row: their J^T J is the
    // model's constant regularizer_hessian. The dense rows' J_z = J M by M's blocks: the root
    // columns as they are, the pose space's hinge columns times the basis
    const auto dense = jacobian.topRows(dense_rows);
    jz_.leftCols<6>() = dense.middleCols<6>(objective_.root_dof());
    for (std::size_t j = 0; j < space_dof.size(); ++j) {
      jh_.col(static_cast<Eigen::Index>(j)) = dense.col(space_dof[j]);
    }
    jz_.rightCols(jz_.cols() - 6).noalias() = jh_ * objective_.space().components;
    hessian_.noalias() = jz_.transpose() * jz_;
    hessian_ += gn.regularizer_hessian;
    regularizer_gradient_.noalias() =
        jacobian.bottomRows(jacobian.rows() - dense_rows).transpose() *
        residual.tail(residual.size() - dense_rows);
    gradient_.noalias() = jz_.transpose() * residual.head(dense_rows);
    gradient_.noalias() += gn.map.transpose() * regularizer_gradient_;
    const double start_cost = cost;
    const bool accepted = lm_step(
        hessian_, gradient_, gn.lm, lm_, damping, cost,
        [&](const Eigen::VectorXd& step) {
          tangent_.noalias() = gn.map * step;
          trial_ = q;
          qpos_integrate(model, trial_, tangent_);
          ++evaluations_;
          return objective_.evaluate(trial_);
        },
        [&] { q = trial_; });
    // converged: the step no longer pays for another Jacobian; a rejected step leaves the last
    // evaluation off the current pose, so the frame ends either way
    if (!accepted || start_cost - cost <= options.relative_tolerance * start_cost) break;
  }
  return cost;
}

}  // namespace forcecap
