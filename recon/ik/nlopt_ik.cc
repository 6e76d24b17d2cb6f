#include "recon/ik/nlopt_ik.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <nlopt.h>

namespace forcecap {

NloptModel::NloptModel(const BodyModel& model, const IkOptions& ik_options)
    : options(ik_options.nlopt) {
  if (options.max_evaluations < 1 || !(options.relative_tolerance >= 0)) {
    throw std::invalid_argument("NloptFullOptions: max_evaluations >= 1, relative_tolerance >= 0");
  }
  limits = dof_limits(model);
}

NloptIk::NloptIk(const BodyModel& model, const PoseSpace& space, const IkOptions& options)
    : objective_(model, space, options.weights) {
  const int nv = model.nv();
  base_ = Eigen::VectorXd::Zero(model.nq());
  trial_ = Eigen::VectorXd::Zero(model.nq());
  x_ = Eigen::VectorXd::Zero(nv);
  lower_ = Eigen::VectorXd::Zero(nv);
  upper_ = Eigen::VectorXd::Zero(nv);
  nlopt_opt opt = nlopt_create(NLOPT_LD_LBFGS, static_cast<unsigned>(nv));
  if (opt == nullptr) throw std::runtime_error("NloptIk: nlopt_create failed");
  opt_ = opt;
  nlopt_set_min_objective(opt, &NloptIk::cost, this);
  nlopt_set_maxeval(opt, options.nlopt.max_evaluations);
  nlopt_set_ftol_rel(opt, options.nlopt.relative_tolerance);
}

NloptIk::~NloptIk() {
  if (opt_ != nullptr) nlopt_destroy(static_cast<nlopt_opt>(opt_));
}

double NloptIk::cost(unsigned n, const double* x, double* grad, void* self) {
  auto* s = static_cast<NloptIk*>(self);
  ++s->evaluations_;
  const Eigen::Map<const Eigen::VectorXd> step(x, n);
  s->trial_ = s->base_;
  qpos_integrate(s->objective_.model(), s->trial_, step);
  if (grad == nullptr) return s->objective_.evaluate(s->trial_);
  const double f = s->objective_.evaluate_with_jacobian(s->trial_);
  Eigen::Map<Eigen::VectorXd>(grad, n).noalias() =
      s->objective_.jacobian().transpose() * s->objective_.residual();
  return f;
}

double NloptIk::solve(const NloptModel& nm, const IkTargets& targets, const Eigen::VectorXd& q_prev,
                      Eigen::VectorXd& q) {
  objective_.set_frame(targets, q_prev);
  evaluations_ = 0;
  // closed-form root translation, then the warm start is the base of the step
  objective_.evaluate(q);
  q.segment<3>(objective_.root_qpos()) += objective_.best_translation();
  base_ = q;
  // bounds of the step: the joint limits relative to the warm start (which may lie outside)
  step_bounds(nm.limits, q, lower_, upper_);
  auto opt = static_cast<nlopt_opt>(opt_);
  nlopt_set_lower_bounds(opt, lower_.data());
  nlopt_set_upper_bounds(opt, upper_.data());
  x_.setZero();
  double f = 0;
  nlopt_optimize(opt, x_.data(), &f);
  q = base_;
  qpos_integrate(objective_.model(), q, x_);
  return objective_.evaluate(q);
}

}  // namespace forcecap
