#include "recon/ik/footskate_cleanup.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <nlopt.h>

namespace forcecap {

namespace {

using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix6 = Eigen::Matrix<double, 6, 6>;

double quadratic(const Matrix6& a, const Vector6& g, const Vector6& d) {
  return g.dot(d) + 0.5 * d.dot(a * d);
}

// min 0.5 d^T a d + g^T d over lo <= d <= hi (a positive definite, lo <= 0 <= hi) by projected
// Newton: the Newton step on the coordinates not held at a bound, projected into the box and
// halved until the quadratic decreases
Vector6 box_qp(const Matrix6& a, const Vector6& g, const Vector6& lo, const Vector6& hi) {
  Vector6 d = Vector6::Zero();
  double value = 0;
  for (int iteration = 0; iteration < 20; ++iteration) {
    const Vector6 grad = a * d + g;
    // a coordinate at a bound with the gradient pushing outward stays there
    Matrix6 reduced = a;
    Vector6 rhs = -grad;
    for (int i = 0; i < 6; ++i) {
      const bool held = (d(i) <= lo(i) && grad(i) > 0) || (d(i) >= hi(i) && grad(i) < 0);
      if (!held) continue;
      reduced.row(i).setZero();
      reduced.col(i).setZero();
      reduced(i, i) = 1;
      rhs(i) = 0;
    }
    const Eigen::LLT<Matrix6> llt(reduced);
    if (llt.info() != Eigen::Success) break;
    const Vector6 step = llt.solve(rhs);
    // the longest halving of the step that lowers the quadratic
    bool moved = false;
    for (double t = 1; t > 1e-6 && !moved; t *= 0.5) {
      const Vector6 trial = (d + t * step).cwiseMax(lo).cwiseMin(hi);
      const double v = quadratic(a, g, trial);
      if (v < value) {
        d = trial;
        value = v;
        moved = true;
      }
    }
    if (!moved) break;
  }
  return d;
}

}  // namespace

FootskateModel::FootskateModel(const BodyModel& model, const FootskateOptions& options_in)
    : options(options_in) {
  if (options.solver != FootskateOptions::kDampedLeastSquares &&
      options.solver != FootskateOptions::kNlopt) {
    throw std::invalid_argument("FootskateOptions: unknown solver");
  }
  if (!(options.foot_weight > 0) || !(options.stay_weight >= 0) || options.max_iterations < 1 ||
      !(options.cost_tolerance >= 0) || !(options.initial_damping > 0) ||
      options.max_evaluations < 1 || !(options.relative_tolerance >= 0) ||
      !(options.absolute_tolerance >= 0)) {
    throw std::invalid_argument("FootskateOptions: foot_weight > 0, stay_weight >= 0, "
                                "max_iterations >= 1, cost_tolerance >= 0, initial_damping > 0, "
                                "max_evaluations >= 1, tolerances >= 0");
  }
  const mjModel* m = model.model();
  const std::array<const char*, 6> joints = {"hip_x", "hip_y", "hip_z", "knee", "ankle_x", "ankle_y"};
  for (int side = 0; side < 2; ++side) {
    const std::string prefix = side == 0 ? "l" : "r";
    FootskateLeg& leg = legs[side];
    for (int j = 0; j < 6; ++j) {
      const std::string name = prefix + joints[j];
      const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
      if (id < 0) throw std::invalid_argument("FootskateCleanup: the body has no joint '" + name + "'");
      leg.qpos[j] = m->jnt_qposadr[id];
      leg.dof[j] = m->jnt_dofadr[id];
      const bool limited = m->jnt_limited[id] != 0;
      leg.lower(j) = limited ? m->jnt_range[2 * id] : -HUGE_VAL;
      leg.upper(j) = limited ? m->jnt_range[2 * id + 1] : HUGE_VAL;
    }
    leg.heel = model.site((prefix + "heel").c_str());
    leg.toe = model.site((prefix + "toe").c_str());
  }
}

FootskateCleanup::FootskateCleanup(const BodyModel& model, const FootskateModel& fm)
    : model_(model),
      data_(model),
      q_(Eigen::VectorXd::Zero(model.nq())),
      heel_jac_(Jacobian3::Zero(3, model.nv())),
      toe_jac_(Jacobian3::Zero(3, model.nv())) {
  if (fm.options.solver != FootskateOptions::kNlopt) return;
  const FootskateOptions& options = fm.options;
  for (int side = 0; side < 2; ++side) {
    const FootskateLeg& leg = fm.legs[side];
    // one nlopt problem per leg, created once
    nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, 6);
    if (opt == nullptr) throw std::runtime_error("FootskateCleanup: nlopt_create failed");
    opt_[side] = opt;
    nlopt_set_lower_bounds(opt, leg.lower.data());
    nlopt_set_upper_bounds(opt, leg.upper.data());
    nlopt_set_min_objective(opt, &FootskateCleanup::nlopt_cost, this);
    nlopt_set_maxeval(opt, options.max_evaluations);
    nlopt_set_ftol_rel(opt, options.relative_tolerance);
    nlopt_set_ftol_abs(opt, options.absolute_tolerance);
  }
}

FootskateCleanup::~FootskateCleanup() {
  for (void* opt : opt_) {
    if (opt != nullptr) nlopt_destroy(static_cast<nlopt_opt>(opt));
  }
}

double FootskateCleanup::evaluate(const FootskateModel& fm, const FootskateLeg& leg, const Vector6& x,
                                  Residual& r, LegJacobian* jac) {
  ++evaluations_;
  for (int j = 0; j < 6; ++j) q_(leg.qpos[j]) = x(j);
  set_state(model_, data_, q_);
  const double wf = fm.options.foot_weight;
  const double ws = fm.options.stay_weight;
  r.segment<3>(0) = wf * (site_position(model_, data_, leg.heel) - heel_target_);
  r.segment<3>(3) = wf * (site_position(model_, data_, leg.toe) - toe_target_);
  r.segment<6>(6) = ws * (x - start_);
  if (jac != nullptr) {
    // the site Jacobians' leg columns
    site_jacobian(model_, data_, leg.heel, heel_jac_);
    site_jacobian(model_, data_, leg.toe, toe_jac_);
    for (int j = 0; j < 6; ++j) {
      jac->block<3, 1>(0, j) = wf * heel_jac_.col(leg.dof[j]);
      jac->block<3, 1>(3, j) = wf * toe_jac_.col(leg.dof[j]);
    }
    jac->bottomRows<6>() = ws * Matrix6::Identity();
  }
  return 0.5 * r.squaredNorm();
}

void FootskateCleanup::solve_damped(const FootskateModel& fm, const FootskateLeg& leg, Vector6& x) {
  const FootskateOptions& options = fm.options;
  double cost = evaluate(fm, leg, x, residual_, &jac_);
  double damping = options.initial_damping;
  double growth = 2;
  for (int pass = 1; pass < options.max_iterations; ++pass) {
    const Vector6 g = jac_.transpose() * residual_;
    const Matrix6 h = jac_.transpose() * jac_;
    // Marquardt damping on the diagonal, with a floor so that a zero column (w_s = 0) still damps
    const Vector6 diagonal = h.diagonal().cwiseMax(1e-12 * h.diagonal().maxCoeff());
    Matrix6 a = h;
    a.diagonal() += damping * diagonal;
    const Vector6 d = box_qp(a, g, leg.lower - x, leg.upper - x);
    // converged when the Gauss-Newton model promises almost nothing
    const double predicted = -(g.dot(d) + 0.5 * d.dot(h * d));
    if (!(predicted > options.cost_tolerance * cost)) break;
    const Vector6 trial = (x + d).cwiseMax(leg.lower).cwiseMin(leg.upper);
    const double trial_cost = evaluate(fm, leg, trial, trial_residual_, &trial_jac_);
    if (trial_cost < cost) {
      // Nielsen's update: less damping the better the model predicted the decrease
      const double rho = (cost - trial_cost) / predicted;
      damping *= std::max(1.0 / 3.0, 1 - std::pow(2 * rho - 1, 3));
      damping = std::max(damping, 1e-12);
      growth = 2;
      x = trial;
      cost = trial_cost;
      residual_ = trial_residual_;
      jac_ = trial_jac_;
    } else {
      damping *= growth;
      growth *= 2;
    }
  }
}

double FootskateCleanup::nlopt_cost(unsigned /*n*/, const double* x, double* grad, void* self) {
  auto* c = static_cast<FootskateCleanup*>(self);
  const Vector6 angles = Eigen::Map<const Vector6>(x);
  const double cost =
      c->evaluate(*c->fm_, *c->leg_, angles, c->residual_, grad != nullptr ? &c->jac_ : nullptr);
  if (grad != nullptr) {
    Eigen::Map<Vector6> gradient(grad);
    gradient = c->jac_.transpose() * c->residual_;
  }
  return cost;
}

void FootskateCleanup::solve_nlopt(const FootskateModel& fm, int side, Vector6& x) {
  fm_ = &fm;
  leg_ = &fm.legs[side];
  double f = 0;
  nlopt_optimize(static_cast<nlopt_opt>(opt_[side]), x.data(), &f);
  // the residual at the returned point, which need not be the last one evaluated
  evaluate(fm, *leg_, x, residual_, nullptr);
}

void FootskateCleanup::apply(const FootskateModel& fm, const IkTargets& targets, Eigen::VectorXd& q) {
  if (q.size() != model_.nq()) {
    throw std::invalid_argument("FootskateCleanup::apply: q has size " + std::to_string(q.size()));
  }
  max_error_ = 0;
  evaluations_ = 0;
  for (int side = 0; side < 2; ++side) {
    const int heel_site = side == 0 ? kLeftHeel : kRightHeel;
    const int toe_site = side == 0 ? kLeftToe : kRightToe;
    if (!targets.foot_loaded[side]) continue;
    if (!(targets.site_weight[heel_site] > 0) && !(targets.site_weight[toe_site] > 0)) continue;
    const FootskateLeg& leg = fm.legs[side];
    q_ = q;
    heel_target_ = targets.sites[heel_site];
    toe_target_ = targets.sites[toe_site];
    // start from the main solution, inside the limits
    for (int j = 0; j < 6; ++j) start_(j) = std::clamp(q(leg.qpos[j]), leg.lower(j), leg.upper(j));
    Vector6 x = start_;
    if (fm.options.solver == FootskateOptions::kNlopt) {
      solve_nlopt(fm, side, x);
    } else {
      solve_damped(fm, leg, x);
    }
    for (int j = 0; j < 6; ++j) q(leg.qpos[j]) = x(j);
    // final error of this foot, from the residual at x
    const double wf = fm.options.foot_weight;
    max_error_ = std::max({max_error_, residual_.segment<3>(0).norm() / wf,
                           residual_.segment<3>(3).norm() / wf});
  }
}

}  // namespace forcecap
