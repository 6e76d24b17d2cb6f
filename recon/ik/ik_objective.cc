#include "recon/ik/ik_objective.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace forcecap {
namespace {

void check_weight(double w, const char* name) {
  if (!(w >= 0) || !std::isfinite(w)) {
    throw std::invalid_argument(std::string("IkWeights: '") + name + "' must be finite and >= 0");
  }
}

// the stance prior's per-DOF hinge qpos addresses (-1 elsewhere), after checking its sizes and
// weights; empty without a stance prior
std::vector<int> checked_stance_qpos(const BodyModel& model, const StancePrior& stance) {
  if (stance.rest.size() == 0) return {};
  if (stance.rest.size() != model.nq() || stance.weight.size() != model.nv() || !stance.rest.allFinite()) {
    throw std::invalid_argument("IkWeights: the stance prior needs a finite rest pose of size nq (" +
                                std::to_string(model.nq()) + ") and a weight per DOF (" +
                                std::to_string(model.nv()) + ")");
  }
  const Eigen::VectorXi hinge_qpos = dof_limits(model).dof_qpos;
  std::vector<int> qpos(static_cast<std::size_t>(model.nv()), -1);
  for (int dof = 0; dof < model.nv(); ++dof) {
    check_weight(stance.weight(dof), "stance.weight");
    if (hinge_qpos(dof) < 0 && stance.weight(dof) != 0) {
      throw std::invalid_argument("IkWeights: the stance prior weighs DOF " + std::to_string(dof) +
                                  ", which is not a hinge");
    }
    qpos[static_cast<std::size_t>(dof)] = hinge_qpos(dof);
  }
  return qpos;
}

}  // namespace

DofLimits dof_limits(const BodyModel& model) {
  const mjModel* m = model.model();
  const int nv = model.nv();
  DofLimits limits{Eigen::VectorXd::Constant(nv, -HUGE_VAL), Eigen::VectorXd::Constant(nv, HUGE_VAL),
                   Eigen::VectorXi::Constant(nv, -1)};
  std::vector<bool> in_body(static_cast<std::size_t>(m->nbody), false);
  for (const int b : model.bodies()) in_body[static_cast<std::size_t>(b)] = true;
  for (int dof = 0; dof < nv; ++dof) {
    const int joint = m->dof_jntid[dof];
    if (!in_body[static_cast<std::size_t>(m->dof_bodyid[dof])]) {
      limits.lower(dof) = limits.upper(dof) = 0;
      continue;
    }
    if (m->jnt_type[joint] != mjJNT_HINGE) continue;
    limits.dof_qpos(dof) = m->jnt_qposadr[joint];
    if (m->jnt_limited[joint] != 0) {
      limits.lower(dof) = m->jnt_range[2 * joint];
      limits.upper(dof) = m->jnt_range[2 * joint + 1];
    }
  }
  return limits;
}

void step_bounds(const DofLimits& limits, const Eigen::Ref<const Eigen::VectorXd>& q,
                 Eigen::Ref<Eigen::VectorXd> lower, Eigen::Ref<Eigen::VectorXd> upper) {
  for (Eigen::Index dof = 0; dof < limits.lower.size(); ++dof) {
    const int adr = limits.dof_qpos(dof);
    if (adr < 0) {
      lower(dof) = limits.lower(dof);
      upper(dof) = limits.upper(dof);
    } else {
      lower(dof) = std::min(limits.lower(dof) - q(adr), 0.0);
      upper(dof) = std::max(limits.upper(dof) - q(adr), 0.0);
    }
  }
}

IkObjective::IkObjective(const BodyModel& model, const PoseSpace& space, const IkWeights& weights)
    : model_(model),
      space_(space),
      weights_(weights),
      data_(model),
      q_prev_(Eigen::VectorXd::Zero(model.nq())),
      qvel_(Eigen::VectorXd::Zero(model.nv())) {
  check_weight(weights.com, "com");
  check_weight(weights.linear_momentum, "linear_momentum");
  check_weight(weights.angular_momentum, "angular_momentum");
  check_weight(weights.hand, "hand");
  check_weight(weights.foot, "foot");
  check_weight(weights.previous, "previous");
  check_weight(weights.mean, "mean");
  if (!(weights.angular_momentum_saturation > 0)) {
    throw std::invalid_argument("IkWeights: 'angular_momentum_saturation' must be > 0");
  }
  const mjModel* m = model.model();
  for (int s = 0; s < kIkSiteCount; ++s) site_ids_[s] = model.site(kIkSiteNames[s]);
  root_qpos_ = model.qpos_index("root");
  root_dof_ = model.dof_index("root");
  // pose-space columns must be hinges of this body
  for (const std::string& name : space.joint_names) {
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    if (id < 0 || m->jnt_type[id] != mjJNT_HINGE) {
      throw std::invalid_argument("IkObjective: pose-space joint '" + name +
                                  "' is not a hinge of the body");
    }
    space_qpos_.push_back(m->jnt_qposadr[id]);
    space_dof_.push_back(m->jnt_dofadr[id]);
  }
  if (space.mean.size() != static_cast<Eigen::Index>(space.joint_names.size())) {
    throw std::invalid_argument("IkObjective: pose-space mean and joint names differ in size");
  }
  mean_row_ = kPreviousRow + model.nv();
  stance_qpos_ = checked_stance_qpos(model, weights.stance);
  int rows = mean_row_ + space.n_dof();
  if (!stance_qpos_.empty()) {
    stance_row_ = rows;
    rows += model.nv();
  }
  row_weight_ = Eigen::VectorXd::Zero(rows);
  error_ = Eigen::VectorXd::Zero(rows);
  shift_gain_ = Eigen::VectorXd::Zero(rows);
  shift_axis_.assign(static_cast<std::size_t>(rows), 0);
  residual_ = Eigen::VectorXd::Zero(rows);
  jacobian_ = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>::Zero(
      rows, model.nv());
  jac3_ = Jacobian3::Zero(3, model.nv());
  centroidal_ = Jacobian6::Zero(6, model.nv());
  // rows that move with the root translation: COM, sites, previous-frame translation (gain 1)
  for (int k = 0; k < 3; ++k) {
    shift_axis_[kComRow + k] = k;
    shift_gain_(kComRow + k) = 1.0;
    shift_axis_[kLinearMomentumRow + k] = k;
    shift_axis_[kPreviousRow + root_dof_ + k] = k;
    shift_gain_(kPreviousRow + root_dof_ + k) = 1.0;
    for (int s = 0; s < kIkSiteCount; ++s) {
      shift_axis_[kSiteRow + 3 * s + k] = k;
      shift_gain_(kSiteRow + 3 * s + k) = 1.0;
    }
  }
  IkTargets neutral;
  set_frame(neutral, q_prev_);
}

void IkObjective::set_frame(const IkTargets& targets, const Eigen::Ref<const Eigen::VectorXd>& q_prev) {
  if (!(targets.dt > 0) || !std::isfinite(targets.dt)) {
    throw std::invalid_argument("IkObjective::set_frame: dt must be positive and finite");
  }
  if (q_prev.size() != model_.nq()) {
    throw std::invalid_argument("IkObjective::set_frame: q_prev has size " +
                                std::to_string(q_prev.size()) + ", the model needs " +
                                std::to_string(model_.nq()));
  }
  if (targets.stance_rest != nullptr && targets.stance_rest->size() != model_.nq()) {
    throw std::invalid_argument("IkObjective::set_frame: stance_rest has size " +
                                std::to_string(targets.stance_rest->size()) + ", the model needs " +
                                std::to_string(model_.nq()));
  }
  targets_ = targets;
  q_prev_ = q_prev;
  evaluated_ = false;
  // row weights: option weight times this frame's multiplier
  row_weight_.segment<3>(kComRow).setConstant(weights_.com * targets.com_weight);
  row_weight_.segment<3>(kLinearMomentumRow)
      .setConstant(weights_.linear_momentum * targets.linear_momentum_weight);
  row_weight_.segment<3>(kAngularMomentumRow)
      .setConstant(weights_.angular_momentum * targets.angular_momentum_weight);
  for (int s = 0; s < kIkSiteCount; ++s) {
    const double w = (s <= kRightHand ? weights_.hand : weights_.foot) * targets.site_weight[s];
    row_weight_.segment<3>(kSiteRow + 3 * s).setConstant(w);
  }
  row_weight_.segment(kPreviousRow, model_.nv()).setConstant(weights_.previous);
  row_weight_.segment(mean_row_, space_.n_dof()).setConstant(weights_.mean);
  if (stance_row_ >= 0) row_weight_.segment(stance_row_, model_.nv()) = weights_.stance.weight;
  // the linear momentum moves by m d / h with the root translation d
  shift_gain_.segment<3>(kLinearMomentumRow).setConstant(model_.mass() / targets.dt);
}

void IkObjective::fill_residual(const Eigen::Ref<const Eigen::VectorXd>& q) {
  // velocities from the previous pose, then positions, COM and momenta
  qpos_difference(model_, q, q_prev_, qvel_);
  error_.segment(kPreviousRow, model_.nv()) = qvel_;
  qvel_ /= targets_.dt;
  set_state(model_, data_, q, qvel_);
  // a disabled term's rows (weight 0) are 0 whatever its target holds: a hand without tracking
  // may carry a NaN or a never-set target, and 0 * NaN would poison the cost and the step
  const auto target_rows = [&](int row, const Eigen::Vector3d& value, const Eigen::Vector3d& target) {
    if (row_weight_(row) == 0) {
      error_.segment<3>(row).setZero();
    } else {
      error_.segment<3>(row) = value - target;
    }
  };
  target_rows(kComRow, com(model_, data_), targets_.com);
  target_rows(kLinearMomentumRow, linear_momentum(model_, data_), targets_.linear_momentum);
  target_rows(kAngularMomentumRow, angular_momentum(model_, data_), targets_.angular_momentum);
  for (int s = 0; s < kIkSiteCount; ++s) {
    target_rows(kSiteRow + 3 * s, site_position(model_, data_, site_ids_[s]), targets_.sites[s]);
  }
  for (int j = 0; j < space_.n_dof(); ++j) {
    error_(mean_row_ + j) = q(space_qpos_[j]) - space_.mean(j);
  }
  if (stance_row_ >= 0) {
    const Eigen::VectorXd& rest = targets_.stance_rest != nullptr ? *targets_.stance_rest : weights_.stance.rest;
    for (int dof = 0; dof < model_.nv(); ++dof) {
      const int adr = stance_qpos_[static_cast<std::size_t>(dof)];
      error_(stance_row_ + dof) = adr < 0 ? 0.0 : q(adr) - rest(adr);
    }
  }
  residual_ = row_weight_.cwiseProduct(error_);
  // cauchy saturation of the angular momentum: scale s with 0.5 s^2 u = 0.5 c^2 log(1 + u / c^2)
  angular_scale_ = 1.0;
  const double c = row_weight_(kAngularMomentumRow) * weights_.angular_momentum_saturation;
  const double u = residual_.segment<3>(kAngularMomentumRow).squaredNorm();
  if (std::isfinite(c) && c > 0 && u > 1e-12 * c * c) {
    const double s2 = c * c * std::log1p(u / (c * c)) / u;
    angular_scale_ = std::sqrt(s2);
    residual_.segment<3>(kAngularMomentumRow) *= angular_scale_;
  }
}

double IkObjective::evaluate(const Eigen::Ref<const Eigen::VectorXd>& q) {
  fill_residual(q);
  evaluated_ = true;
  return 0.5 * residual_.squaredNorm();
}

double IkObjective::evaluate_with_jacobian(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const double cost = evaluate(q);
  jacobian_at_last_evaluation();
  return cost;
}

double IkObjective::translate_last_evaluation(const Eigen::Vector3d& d) {
  if (!evaluated_) {
    throw std::logic_error("IkObjective::translate_last_evaluation: no evaluation since set_frame");
  }
  // the saturated angular momentum rows do not move with d (cost_translated)
  for (Eigen::Index i = 0; i < error_.size(); ++i) {
    const double g = shift_gain_(i);
    if (g == 0) continue;
    error_(i) += g * d(shift_axis_[i]);
    residual_(i) = row_weight_(i) * error_(i);
  }
  return 0.5 * residual_.squaredNorm();
}

Eigen::VectorXd IkObjective::regularizer_gram() const {
  const int nv = model_.nv();
  Eigen::VectorXd gram = row_weight_.segment(kPreviousRow, nv).array().square();
  for (int j = 0; j < space_.n_dof(); ++j) gram(space_dof_[j]) += row_weight_(mean_row_ + j) * row_weight_(mean_row_ + j);
  if (stance_row_ >= 0) gram += row_weight_.segment(stance_row_, nv).array().square().matrix();
  return gram;
}

void IkObjective::jacobian_at_last_evaluation() {
  if (!evaluated_) {
    throw std::logic_error("IkObjective::jacobian_at_last_evaluation: no evaluation since set_frame");
  }
  const int nv = model_.nv();
  jacobian_.setZero();
  // momenta: A(q) / h, the dependence of A on q neglected
  centroidal_momentum_matrix(model_, data_, centroidal_);
  // COM: A's linear rows over the mass; sites: MuJoCo's analytic Jacobians
  jacobian_.middleRows<3>(kComRow) = (row_weight_(kComRow) / model_.mass()) * centroidal_.topRows<3>();
  for (int s = 0; s < kIkSiteCount; ++s) {
    const int row = kSiteRow + 3 * s;
    if (row_weight_(row) == 0) continue;
    site_jacobian(model_, data_, site_ids_[s], jac3_);
    jacobian_.middleRows<3>(row) = row_weight_(row) * jac3_;
  }
  jacobian_.middleRows<3>(kLinearMomentumRow) =
      (row_weight_(kLinearMomentumRow) / targets_.dt) * centroidal_.topRows<3>();
  jacobian_.middleRows<3>(kAngularMomentumRow) =
      (row_weight_(kAngularMomentumRow) / targets_.dt) * centroidal_.bottomRows<3>();
  // saturated rows, reweighted least squares: s dr
  jacobian_.middleRows<3>(kAngularMomentumRow) *= angular_scale_;
  // regularizers: identity in the tangent space, on the pose-space hinges
  for (int i = 0; i < nv; ++i) jacobian_(kPreviousRow + i, i) = row_weight_(kPreviousRow + i);
  for (int j = 0; j < space_.n_dof(); ++j) {
    jacobian_(mean_row_ + j, space_dof_[j]) = row_weight_(mean_row_ + j);
  }
  if (stance_row_ >= 0) {
    for (int i = 0; i < nv; ++i) jacobian_(stance_row_ + i, i) = row_weight_(stance_row_ + i);
  }
}

Eigen::Vector3d IkObjective::best_translation() const {
  // per axis: minimize sum w^2 (e + g d)^2
  Eigen::Vector3d num = Eigen::Vector3d::Zero();
  Eigen::Vector3d den = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < error_.size(); ++i) {
    const double g = shift_gain_(i);
    if (g == 0) continue;
    const double w2 = row_weight_(i) * row_weight_(i);
    num(shift_axis_[i]) += w2 * g * error_(i);
    den(shift_axis_[i]) += w2 * g * g;
  }
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (int k = 0; k < 3; ++k) {
    if (den(k) > 0) d(k) = -num(k) / den(k);
  }
  return d;
}

double IkObjective::cost_translated(const Eigen::Vector3d& d) const {
  // the angular momentum rows keep their saturated residual, the rest shift with d
  double sum = residual_.segment<3>(kAngularMomentumRow).squaredNorm();
  for (Eigen::Index i = 0; i < error_.size(); ++i) {
    if (i >= kAngularMomentumRow && i < kAngularMomentumRow + 3) continue;
    const double r = row_weight_(i) * (error_(i) + shift_gain_(i) * d(shift_axis_[i]));
    sum += r * r;
  }
  return 0.5 * sum;
}

}  // namespace forcecap
