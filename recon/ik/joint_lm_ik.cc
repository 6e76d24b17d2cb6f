#include "recon/ik/joint_lm_ik.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include <Eigen/Cholesky>

namespace forcecap {

namespace {

// the options of the coarse PCA-space stage: the joint-space options' damping, its iterations
IkOptions coarse_options(const IkOptions& options) {
  IkOptions o = options;
  const JointLmOptions& j = options.joint_lm;
  o.gauss_newton.iterations = std::max(1, j.coarse_iterations);
  o.gauss_newton.max_retries = j.max_retries;
  o.gauss_newton.relative_tolerance = j.relative_tolerance;
  o.gauss_newton.initial_damping = j.initial_damping;
  o.gauss_newton.min_damping = j.min_damping;
  o.gauss_newton.max_damping = j.max_damping;
  return o;
}

void check(const JointLmOptions& o) {
  if (o.coarse_iterations < 0 || o.iterations < 1 || o.max_retries < 0 || !(o.initial_damping > 0) ||
      !(o.min_damping > 0) || !(o.max_damping >= o.min_damping) || !(o.relative_tolerance >= 0) ||
      !(o.prior_weight >= 0) || !std::isfinite(o.prior_weight) || !(o.min_sigma_perp > 0)) {
    throw std::invalid_argument(
        "JointLmOptions: coarse_iterations >= 0, iterations >= 1, max_retries >= 0, damping factors "
        "positive with min <= max, relative_tolerance >= 0, prior_weight finite and >= 0, "
        "min_sigma_perp > 0");
  }
}

// standard deviation off the kept components: the mean variance of the discarded ones
double discarded_sigma(const PoseSpace& space, double floor) {
  const int kept = space.n_kept();
  const int dof = space.n_dof();
  if (kept >= dof || kept == 0 || space.explained.size() != dof || !(space.explained(0) > 0)) return floor;
  const double total = space.variance(0) / space.explained(0);
  const double discarded = total * std::max(0.0, 1.0 - space.explained.head(kept).sum());
  return std::max(floor, std::sqrt(discarded / (dof - kept)));
}

}  // namespace

JointLmModel::JointLmModel(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : options((check(options.joint_lm), options.joint_lm)),
      coarse(model, space, coarse_options(options)) {
  const IkObjective objective(model, space, options.weights);
  const int nv = model.nv();
  limits = dof_limits(model);
  // the prior's precision on the hinge DOFs of the pose space
  sigma_perp = discarded_sigma(space, options.joint_lm.min_sigma_perp);
  const int n = space.n_dof();
  const Eigen::MatrixXd& c = space.components;
  Eigen::MatrixXd p = (Eigen::MatrixXd::Identity(n, n) - c * c.transpose()) / (sigma_perp * sigma_perp);
  for (int k = 0; k < space.n_kept(); ++k) {
    const double var = std::max(space.variance(k), sigma_perp * sigma_perp);
    p += c.col(k) * c.col(k).transpose() / var;
  }
  p *= options.joint_lm.prior_weight * options.joint_lm.prior_weight;
  precision = Eigen::MatrixXd::Zero(nv, nv);
  const std::vector<int>& dofs = objective.space_dof();
  for (int a = 0; a < n; ++a) {
    for (int b = 0; b < n; ++b) precision(dofs[a], dofs[b]) = p(a, b);
  }
}

JointLmIk::JointLmIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : coarse_(model, space, coarse_options(options)), objective_(model, space, options.weights) {
  const int nv = model.nv();
  hessian_ = Eigen::MatrixXd::Zero(nv, nv);
  gradient_ = Eigen::VectorXd::Zero(nv);
  system_ = Eigen::MatrixXd::Zero(nv, nv);
  rhs_ = Eigen::VectorXd::Zero(nv);
  step_ = Eigen::VectorXd::Zero(nv);
  step_lower_ = Eigen::VectorXd::Zero(nv);
  step_upper_ = Eigen::VectorXd::Zero(nv);
  free_ = Eigen::VectorXi::Zero(nv);
  held_ = Eigen::VectorXi::Zero(nv);
  deviation_ = Eigen::VectorXd::Zero(nv);
  prior_grad_ = Eigen::VectorXd::Zero(nv);
  trial_ = Eigen::VectorXd::Zero(model.nq());
}

void JointLmIk::deviation(const Eigen::VectorXd& q) {
  const PoseSpace& space = objective_.space();
  const std::vector<int>& qpos = objective_.space_qpos();
  const std::vector<int>& dofs = objective_.space_dof();
  for (int j = 0; j < space.n_dof(); ++j) deviation_(dofs[j]) = q(qpos[j]) - space.mean(j);
}

double JointLmIk::prior_cost(const JointLmModel& jm, const Eigen::VectorXd& q) {
  deviation(q);
  prior_grad_.noalias() = jm.precision * deviation_;
  return 0.5 * deviation_.dot(prior_grad_);
}

double JointLmIk::total_cost(const JointLmModel& jm, const Eigen::VectorXd& q) {
  return objective_.evaluate(q) + prior_cost(jm, q);
}

// Solves the damped normal equations over the free DOFs; a DOF whose step leaves the box is held
// at its bound and the others re-solved with it held (at most three passes; a held DOF is not
// released within a frame's step), then the step is clamped into the box. Returns false, with no
// step, when a Cholesky factorization fails.
bool JointLmIk::box_step(double damping) {
  const int nv = static_cast<int>(step_.size());
  held_.setZero();
  step_.setZero();
  bool factorized = false;
  for (int pass = 0; pass < 3; ++pass) {
    int nf = 0;
    for (int i = 0; i < nv; ++i) {
      // a DOF with an empty box (outside the body) is never free
      if (held_(i) == 0 && step_lower_(i) < step_upper_(i)) free_(nf++) = i;
    }
    if (nf == 0) break;
    for (int a = 0; a < nf; ++a) {
      const int i = free_(a);
      double r = -gradient_(i);
      for (int k = 0; k < nv; ++k) {
        if (held_(k) != 0) r -= hessian_(i, k) * step_(k);
      }
      rhs_(a) = r;
      for (int b = 0; b < nf; ++b) system_(a, b) = hessian_(i, free_(b));
      system_(a, a) += damping * (hessian_(i, i) + 1e-9);
    }
    Eigen::Ref<Eigen::MatrixXd> block = system_.topLeftCorner(nf, nf);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(block);
    factorized = llt.info() == Eigen::Success;
    if (!factorized) return false;  // no step: the caller raises the damping
    Eigen::Ref<Eigen::VectorXd> x = rhs_.head(nf);
    llt.solveInPlace(x);
    bool clamped = false;
    for (int a = 0; a < nf; ++a) {
      const int i = free_(a);
      step_(i) = rhs_(a);
      if (step_(i) < step_lower_(i) || step_(i) > step_upper_(i)) {
        step_(i) = std::clamp(step_(i), step_lower_(i), step_upper_(i));
        held_(i) = 1;
        clamped = true;
      }
    }
    if (!clamped) break;
  }
  for (int i = 0; i < nv; ++i) step_(i) = std::clamp(step_(i), step_lower_(i), step_upper_(i));
  return factorized;
}

double JointLmIk::solve(const JointLmModel& jm, const IkTargets& targets, const Eigen::VectorXd& q_prev,
                        Eigen::VectorXd& q) {
  const JointLmOptions& o = jm.options;
  evaluations_ = 0;
  jacobian_evaluations_ = 0;
  if (o.coarse_iterations > 0) {
    coarse_.solve(jm.coarse, targets, q_prev, q);
    evaluations_ += coarse_.evaluations();
    jacobian_evaluations_ += coarse_.jacobian_evaluations();
  }
  objective_.set_frame(targets, q_prev);
  const BodyModel& model = objective_.model();
  const int nv = model.nv();
  const int dense_rows = IkObjective::kPreviousRow;
  const int mean_row = IkObjective::kPreviousRow + nv;
  const std::vector<int>& space_dof = objective_.space_dof();
  double damping = o.initial_damping;
  double cost = 0;
  for (int iteration = 0; iteration < o.iterations; ++iteration) {
    if (iteration == 0) {
      cost = objective_.evaluate_with_jacobian(q) + prior_cost(jm, q);
      ++evaluations_;
    } else {
      // the accepted trial, at q, was the last evaluation of the objective and of the prior (its
      // gradient included): only the Jacobian is missing, bit for bit as evaluated afresh
      objective_.jacobian_at_last_evaluation();
    }
    ++jacobian_evaluations_;
    // normal equations: the dense rows, the diagonal regularizer rows, the prior's precision
    const auto& jac = objective_.jacobian();
    hessian_.noalias() = jac.topRows(dense_rows).transpose() * jac.topRows(dense_rows);
    for (int i = 0; i < nv; ++i) hessian_(i, i) += jac(dense_rows + i, i) * jac(dense_rows + i, i);
    for (std::size_t j = 0; j < space_dof.size(); ++j) {
      const int d = space_dof[j];
      const double w = jac(mean_row + static_cast<int>(j), d);
      hessian_(d, d) += w * w;
    }
    // the stance prior's rows are diagonal too
    if (const int stance_row = objective_.stance_row(); stance_row >= 0) {
      for (int i = 0; i < nv; ++i) hessian_(i, i) += jac(stance_row + i, i) * jac(stance_row + i, i);
    }
    hessian_ += jm.precision;
    gradient_.noalias() = jac.transpose() * objective_.residual();
    gradient_ += prior_grad_;
    // this iteration's box: the limits relative to q (a hinge already outside may only move back)
    step_bounds(jm.limits, q, step_lower_, step_upper_);
    const double start_cost = cost;
    bool accepted = false;
    for (int retry = 0; retry <= o.max_retries; ++retry) {
      if (!box_step(damping)) {
        damping = std::min(damping * 4.0, o.max_damping);
        continue;
      }
      trial_ = q;
      qpos_integrate(model, trial_, step_);
      const double trial_cost = total_cost(jm, trial_);
      ++evaluations_;
      if (trial_cost < cost) {
        q = trial_;
        cost = trial_cost;
        damping = std::max(damping / 3.0, o.min_damping);
        accepted = true;
        break;
      }
      damping = std::min(damping * 4.0, o.max_damping);
    }
    if (!accepted || start_cost - cost <= o.relative_tolerance * start_cost) break;
  }
  return cost;
}

}  // namespace forcecap
