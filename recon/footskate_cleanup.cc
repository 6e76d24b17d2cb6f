#include "recon/footskate_cleanup.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <nlopt.h>

namespace forcecap {

FootskateCleanup::FootskateCleanup(const BodyModel& model, const FootskateOptions& options)
    : model_(model),
      options_(options),
      data_(model),
      q_(Eigen::VectorXd::Zero(model.nq())),
      heel_jac_(Jacobian3::Zero(3, model.nv())),
      toe_jac_(Jacobian3::Zero(3, model.nv())) {
  if (!(options.foot_weight > 0) || !(options.stay_weight >= 0) || options.max_evaluations < 1 ||
      !(options.relative_tolerance >= 0) || !(options.absolute_tolerance >= 0)) {
    throw std::invalid_argument("FootskateOptions: foot_weight > 0, stay_weight >= 0, "
                                "max_evaluations >= 1, tolerances >= 0");
  }
  const mjModel* m = model.model();
  const std::array<const char*, 6> joints = {"hip_x", "hip_y", "hip_z", "knee", "ankle_x", "ankle_y"};
  for (int side = 0; side < 2; ++side) {
    const std::string prefix = side == 0 ? "l" : "r";
    Leg& leg = legs_[side];
    for (int j = 0; j < 6; ++j) {
      const std::string name = prefix + joints[j];
      const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      if (id < 0) throw std::invalid_argument("FootskateCleanup: the body has no joint '" + name + "'");
      leg.qpos[j] = m->jnt_qposadr[id];
      leg.dof[j] = m->jnt_dofadr[id];
      const bool limited = m->jnt_limited[id] != 0;
      leg.lower[j] = limited ? m->jnt_range[2 * id] : -HUGE_VAL;
      leg.upper[j] = limited ? m->jnt_range[2 * id + 1] : HUGE_VAL;
    }
    leg.heel = model.site((prefix + "heel").c_str());
    leg.toe = model.site((prefix + "toe").c_str());
    // one nlopt problem per leg, created once
    nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, 6);
    if (opt == nullptr) throw std::runtime_error("FootskateCleanup: nlopt_create failed");
    leg.opt = opt;
    nlopt_set_lower_bounds(opt, leg.lower.data());
    nlopt_set_upper_bounds(opt, leg.upper.data());
    nlopt_set_min_objective(opt, &FootskateCleanup::leg_cost, this);
    nlopt_set_maxeval(opt, options.max_evaluations);
    nlopt_set_ftol_rel(opt, options.relative_tolerance);
    nlopt_set_ftol_abs(opt, options.absolute_tolerance);
  }
}

FootskateCleanup::~FootskateCleanup() {
  for (Leg& leg : legs_) {
    if (leg.opt != nullptr) nlopt_destroy(static_cast<nlopt_opt>(leg.opt));
  }
}

double FootskateCleanup::leg_cost(unsigned n, const double* x, double* grad, void* self) {
  auto* c = static_cast<FootskateCleanup*>(self);
  const Leg& leg = *c->leg_;
  for (unsigned j = 0; j < n; ++j) c->q_(leg.qpos[j]) = x[j];
  set_state(c->model_, c->data_, c->q_);
  const Eigen::Vector3d eh = site_position(c->model_, c->data_, leg.heel) - c->heel_target_;
  const Eigen::Vector3d et = site_position(c->model_, c->data_, leg.toe) - c->toe_target_;
  const double wf2 = c->options_.foot_weight * c->options_.foot_weight;
  const double ws2 = c->options_.stay_weight * c->options_.stay_weight;
  double stay = 0;
  for (unsigned j = 0; j < n; ++j) stay += (x[j] - c->start_[j]) * (x[j] - c->start_[j]);
  if (grad != nullptr) {
    // analytic gradient through the site Jacobians' leg columns
    site_jacobian(c->model_, c->data_, leg.heel, c->heel_jac_);
    site_jacobian(c->model_, c->data_, leg.toe, c->toe_jac_);
    for (unsigned j = 0; j < n; ++j) {
      const int dof = leg.dof[j];
      grad[j] = wf2 * (c->heel_jac_.col(dof).dot(eh) + c->toe_jac_.col(dof).dot(et)) +
                ws2 * (x[j] - c->start_[j]);
    }
  }
  return 0.5 * (wf2 * (eh.squaredNorm() + et.squaredNorm()) + ws2 * stay);
}

void FootskateCleanup::apply(const IkTargets& targets, Eigen::VectorXd& q) {
  if (q.size() != model_.nq()) {
    throw std::invalid_argument("FootskateCleanup::apply: q has size " + std::to_string(q.size()));
  }
  max_error_ = 0;
  for (int side = 0; side < 2; ++side) {
    const int heel_site = side == 0 ? kLeftHeel : kRightHeel;
    const int toe_site = side == 0 ? kLeftToe : kRightToe;
    if (!targets.foot_loaded[side]) continue;
    if (!(targets.site_weight[heel_site] > 0) && !(targets.site_weight[toe_site] > 0)) continue;
    const Leg& leg = legs_[side];
    leg_ = &leg;
    q_ = q;
    heel_target_ = targets.sites[heel_site];
    toe_target_ = targets.sites[toe_site];
    // start from the main solution, inside the limits
    std::array<double, 6> x{};
    for (int j = 0; j < 6; ++j) {
      start_[j] = std::clamp(q(leg.qpos[j]), leg.lower[j], leg.upper[j]);
      x[j] = start_[j];
    }
    double f = 0;
    nlopt_optimize(static_cast<nlopt_opt>(leg.opt), x.data(), &f);
    for (int j = 0; j < 6; ++j) q(leg.qpos[j]) = x[j];
    // final error of this foot
    q_ = q;
    set_state(model_, data_, q_);
    max_error_ = std::max({max_error_,
                           (site_position(model_, data_, leg.heel) - heel_target_).norm(),
                           (site_position(model_, data_, leg.toe) - toe_target_).norm()});
  }
}

}  // namespace forcecap
