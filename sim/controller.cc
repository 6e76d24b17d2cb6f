// Tracking controller: computed torque on the floating base, root wrench distributed to the feet.
#include "sim/controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "sim/scene.h"

namespace forcecap {

namespace {

constexpr double kMinShare = 0.05;  // least weight of a planned foot's shear and moments

Eigen::Map<const Eigen::Vector3d> vec3(const mjtNum* p) { return Eigen::Map<const Eigen::Vector3d>(p); }

// world-from-local rotation of a body (MuJoCo stores xmat row-major)
Eigen::Matrix3d body_rotation(const mjData* d, int body) {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(d->xmat + 9 * body);
}

}  // namespace

TrackingController::TrackingController(const mjModel* m, const Humanoid& humanoid,
                                       const ReferenceMotion& reference,
                                       const ControllerConfig& config)
    : config_(config), nq_(m->nq), nv_(m->nv) {
  if (reference.qpos.empty()) throw std::invalid_argument("controller: empty reference motion");
  if (!(reference.dt > 0)) throw std::invalid_argument("controller: reference dt must be > 0");
  for (const Eigen::VectorXd& q : reference.qpos) {
    if (q.size() != nq_) {
      throw std::invalid_argument("controller: reference qpos has " + std::to_string(q.size()) +
                                  " coordinates, the model " + std::to_string(nq_));
    }
  }
  pelvis_ = mj_name2id(m, mjOBJ_BODY, "pelvis");
  if (pelvis_ < 0 || m->body_jntnum[pelvis_] != 1 || m->jnt_type[m->body_jntadr[pelvis_]] != mjJNT_FREE ||
      m->jnt_dofadr[m->body_jntadr[pelvis_]] != 0) {
    throw std::invalid_argument("controller: the model's first joint must be the pelvis free joint");
  }
  const std::array<const char*, 2> sites = {"lfoot", "rfoot"};
  const std::array<const char*, 2> bodies = {"lfoot", "rfoot"};
  for (int f = 0; f < 2; ++f) {
    foot_site_[f] = mj_name2id(m, mjOBJ_SITE, sites[f]);
    foot_body_[f] = mj_name2id(m, mjOBJ_BODY, bodies[f]);
    if (foot_site_[f] < 0 || foot_body_[f] < 0) {
      throw std::invalid_argument(std::string("controller: model lacks foot ") + sites[f]);
    }
  }
  foot_half_ = Eigen::Vector2d(humanoid.foot_length / 2, humanoid.foot_width / 2);

  // which leg each dof belongs to (thigh, shank and foot bodies), -1 for the rest
  dof_leg_.assign(nv_, -1);
  const std::array<const char*, 2> thighs = {"lthigh", "rthigh"};
  for (int f = 0; f < 2; ++f) {
    const int thigh = mj_name2id(m, mjOBJ_BODY, thighs[f]);
    if (thigh < 0) throw std::invalid_argument(std::string("controller: model lacks ") + thighs[f]);
    for (int i = 0; i < nv_; ++i) {
      for (int b = m->dof_bodyid[i]; b > 0; b = m->body_parentid[b]) {
        if (b == thigh) dof_leg_[i] = f;
      }
    }
  }

  // motors: one hinge each, unit gear
  actuator_dof_.resize(m->nu);
  ctrl_min_.resize(m->nu);
  ctrl_max_.resize(m->nu);
  for (int a = 0; a < m->nu; ++a) {
    if (m->actuator_trntype[a] != mjTRN_JOINT) throw std::invalid_argument("controller: non-joint actuator");
    const int joint = m->actuator_trnid[2 * a];
    if (m->jnt_type[joint] != mjJNT_HINGE || m->actuator_gear[6 * a] != 1.0) {
      throw std::invalid_argument("controller: actuators must be unit-gear hinge motors");
    }
    actuator_dof_[a] = m->jnt_dofadr[joint];
    ctrl_min_[a] = m->actuator_ctrllimited[a] ? m->actuator_ctrlrange[2 * a] : -mjMAXVAL;
    ctrl_max_[a] = m->actuator_ctrllimited[a] ? m->actuator_ctrlrange[2 * a + 1] : mjMAXVAL;
  }

  // reference velocities, accelerations and COM by central differences on the manifold
  dt_ = reference.dt;
  q_ref_ = reference.qpos;
  support_ = reference.support;
  const int n = static_cast<int>(q_ref_.size());
  v_ref_.assign(n, Eigen::VectorXd::Zero(nv_));
  a_ref_.assign(n, Eigen::VectorXd::Zero(nv_));
  c_ref_.assign(n, Eigen::Vector3d::Zero());
  cd_ref_.assign(n, Eigen::Vector3d::Zero());
  for (int i = 0; i < n && n > 1; ++i) {
    const int lo = std::max(i - 1, 0), hi = std::min(i + 1, n - 1);
    mj_differentiatePos(m, v_ref_[i].data(), dt_ * (hi - lo), q_ref_[lo].data(), q_ref_[hi].data());
  }
  for (int i = 0; i < n && n > 1; ++i) {
    const int lo = std::max(i - 1, 0), hi = std::min(i + 1, n - 1);
    a_ref_[i] = (v_ref_[hi] - v_ref_[lo]) / (dt_ * (hi - lo));
  }
  DataPtr scratch(mj_makeData(m));
  for (int i = 0; i < n; ++i) {
    std::copy(q_ref_[i].data(), q_ref_[i].data() + nq_, scratch->qpos);
    mj_kinematics(m, scratch.get());
    mj_comPos(m, scratch.get());
    c_ref_[i] = vec3(scratch->subtree_com + 3 * pelvis_);
  }
  for (int i = 0; i < n && n > 1; ++i) {
    const int lo = std::max(i - 1, 0), hi = std::min(i + 1, n - 1);
    cd_ref_[i] = (c_ref_[hi] - c_ref_[lo]) / (dt_ * (hi - lo));
  }
  if (support_.size() != q_ref_.size()) support_.assign(n, {true, true});

  q_.resize(nq_);
  v_.resize(nv_);
  a_.resize(nv_);
  err_.resize(nv_);
  qacc_des_.resize(nv_);
  tau_.resize(nv_);
  tmp_.resize(nv_);
  jacp_.resize(3, nv_);
  jacr_.resize(3, nv_);
}

void TrackingController::interpolate(double t, Eigen::Ref<Eigen::VectorXd> q,
                                     Eigen::Ref<Eigen::VectorXd> v, Eigen::Ref<Eigen::VectorXd> a,
                                     Eigen::Vector3d* c, Eigen::Vector3d* cd,
                                     std::array<bool, 2>* support) const {
  // linear interpolation between frames; root quaternion by normalized lerp
  const int n = static_cast<int>(q_ref_.size());
  const double x = std::clamp(t / dt_, 0.0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(std::floor(x)), n - 1);
  const int i1 = std::min(i0 + 1, n - 1);
  const double w = x - i0;
  q = (1 - w) * q_ref_[i0] + w * q_ref_[i1];
  const double sign = q_ref_[i0].segment<4>(3).dot(q_ref_[i1].segment<4>(3)) < 0 ? -1.0 : 1.0;
  q.segment<4>(3) = (1 - w) * q_ref_[i0].segment<4>(3) + sign * w * q_ref_[i1].segment<4>(3);
  q.segment<4>(3).normalize();
  v = (1 - w) * v_ref_[i0] + w * v_ref_[i1];
  a = (1 - w) * a_ref_[i0] + w * a_ref_[i1];
  *c = (1 - w) * c_ref_[i0] + w * c_ref_[i1];
  *cd = (1 - w) * cd_ref_[i0] + w * cd_ref_[i1];
  *support = support_[w < 0.5 ? i0 : i1];
}

void TrackingController::reference_state(double t, Eigen::Ref<Eigen::VectorXd> qpos,
                                         Eigen::Ref<Eigen::VectorXd> qvel) const {
  Eigen::VectorXd a(nv_);
  Eigen::Vector3d c, cd;
  std::array<bool, 2> support;
  interpolate(t, qpos, qvel, a, &c, &cd, &support);
}

Eigen::Vector3d TrackingController::reference_com(double t) const {
  // the COM track alone: interpolate the stored frames
  const int n = static_cast<int>(c_ref_.size());
  const double x = std::clamp(t / dt_, 0.0, static_cast<double>(n - 1));
  const int i0 = std::min(static_cast<int>(std::floor(x)), n - 1);
  const int i1 = std::min(i0 + 1, n - 1);
  const double w = x - i0;
  return (1 - w) * c_ref_[i0] + w * c_ref_[i1];
}

void TrackingController::step(const mjModel* m, mjData* d) {
  interpolate(d->time, q_, v_, a_, &c_, &cd_, &support_now_);

  // desired accelerations: reference feed-forward plus critically damped error feedback
  mj_differentiatePos(m, err_.data(), 1.0, d->qpos, q_.data());
  const Eigen::Map<const Eigen::VectorXd> qvel(d->qvel, nv_);
  const double kpj = config_.joint_omega * config_.joint_omega;
  const double kdj = 2 * config_.joint_zeta * config_.joint_omega;
  const double kpr = config_.root_omega * config_.root_omega;
  const double kdr = 2 * config_.root_zeta * config_.root_omega;
  const double kps = config_.stance_omega * config_.stance_omega;
  const double kds = 2 * config_.joint_zeta * config_.stance_omega;
  for (int i = 0; i < nv_; ++i) {
    const bool root = i < 6;
    const bool stance = dof_leg_[i] >= 0 && support_now_[dof_leg_[i]];
    const double kp = root ? kpr : stance ? kps : kpj;
    const double kd = root ? kdr : stance ? kds : kdj;
    qacc_des_[i] = a_[i] + kp * err_[i] + kd * (v_[i] - qvel[i]);
  }

  // balance: the root's horizontal acceleration follows the COM error, not the root's
  mj_subtreeVel(m, d);
  const Eigen::Vector3d com = vec3(d->subtree_com + 3 * pelvis_);
  const Eigen::Vector3d com_vel = vec3(d->subtree_linvel + 3 * pelvis_);
  const double kpc = config_.com_omega * config_.com_omega;
  const double kdc = 2 * config_.com_zeta * config_.com_omega;
  for (int k = 0; k < 2; ++k) {
    qacc_des_[k] = a_[k] + kpc * (c_[k] - com[k]) + kdc * (cd_[k] - com_vel[k]);
  }

  // inverse dynamics of the unconstrained body: M qacc + bias - passive
  mj_mulM(m, d, tau_.data(), qacc_des_.data());
  tau_ += Eigen::Map<const Eigen::VectorXd>(d->qfrc_bias, nv_) -
          Eigen::Map<const Eigen::VectorXd>(d->qfrc_passive, nv_);

  // the root's share must come from the supporting feet: the least-effort pair of foot wrenches
  // whose sum about the root equals it (moments cost as forces at a short lever, so roll and pitch
  // go to shifting load between the feet before the ankles)
  const Eigen::Vector3d root_pos = vec3(d->xpos + 3 * pelvis_);
  Eigen::Matrix<double, 6, 1> wrench;
  wrench.head<3>() = tau_.head<3>();
  wrench.tail<3>() = body_rotation(d, pelvis_) * tau_.segment<3>(3);
  const double lever2 = config_.moment_lever * config_.moment_lever;
  std::array<Eigen::Matrix<double, 6, 6>, 2> map;  // foot wrench (at its site) -> root wrench
  for (int f = 0; f < 2; ++f) {
    const Eigen::Vector3d r = vec3(d->site_xpos + 3 * foot_site_[f]) - root_pos;
    Eigen::Matrix3d cross;
    cross << 0, -r.z(), r.y(), r.z(), 0, -r.x(), -r.y(), r.x(), 0;
    map[f].setIdentity();
    map[f].block<3, 3>(3, 0) = cross;
  }
  // minimum-norm split over the given feet; inverse weights: vertical force 1, shear `share`,
  // moments lever^2 x share, where share is the foot's part of the vertical load (friction and
  // the COP range scale with the normal force: a nearly unloaded foot cannot hold shear or moment)
  std::array<Eigen::Matrix<double, 6, 1>, 2> foot_wrench;
  const auto split = [&](const std::array<bool, 2>& feet, const std::array<double, 2>& share) {
    Eigen::Matrix<double, 6, 6> gram = Eigen::Matrix<double, 6, 6>::Zero();
    std::array<Eigen::Matrix<double, 6, 1>, 2> inv_weight;
    for (int f = 0; f < 2; ++f) {
      inv_weight[f] << share[f], share[f], 1.0, lever2 * share[f], lever2 * share[f], lever2 * share[f];
      if (feet[f]) gram += map[f] * inv_weight[f].asDiagonal() * map[f].transpose();
    }
    const Eigen::Matrix<double, 6, 1> multiplier = gram.ldlt().solve(wrench);
    for (int f = 0; f < 2; ++f) {
      foot_wrench[f].setZero();
      if (feet[f]) foot_wrench[f] = inv_weight[f].asDiagonal() * map[f].transpose() * multiplier;
    }
  };
  std::array<bool, 2> feet = support_now_;
  if (feet[0] || feet[1]) split(feet, {1.0, 1.0});
  // second pass: shear and moments in proportion to the vertical load of the first
  if (feet[0] && feet[1]) {
    const double f0 = std::max(foot_wrench[0](2), 0.0), f1 = std::max(foot_wrench[1](2), 0.0);
    if (f0 + f1 > 0) {
      split(feet, {std::max(kMinShare, f0 / (f0 + f1)), std::max(kMinShare, f1 / (f0 + f1))});
    }
  }
  // feet only push: a foot planned to pull leaves the other to carry everything
  if (feet[0] && feet[1] && std::min(foot_wrench[0](2), foot_wrench[1](2)) < 0) {
    feet[foot_wrench[0](2) < foot_wrench[1](2) ? 0 : 1] = false;
    split(feet, {1.0, 1.0});
  }

  for (int f = 0; f < 2; ++f) {
    if (!feet[f]) continue;
    const Eigen::Matrix<double, 6, 1>& w = foot_wrench[f];
    Eigen::Vector3d ff = w.head<3>();
    Eigen::Vector3d mf = w.tail<3>();
    // keep the planned wrench realizable: pushing only, inside the friction cone, COP on the sole
    if (ff.z() <= 0) continue;
    const double fh = ff.head<2>().norm();
    if (fh > config_.friction * ff.z()) ff.head<2>() *= config_.friction * ff.z() / fh;
    const Eigen::Matrix3d rf = body_rotation(d, foot_body_[f]);
    Eigen::Vector3d local = rf.transpose() * mf;
    const double mx = config_.cop_margin * foot_half_.y() * ff.z();
    const double my = config_.cop_margin * foot_half_.x() * ff.z();
    const double mz = config_.friction * foot_half_.y() * ff.z();
    local.x() = std::clamp(local.x(), -mx, mx);
    local.y() = std::clamp(local.y(), -my, my);
    local.z() = std::clamp(local.z(), -mz, mz);
    mf = rf * local;
    // hinge torques that make the feet push with this wrench
    mj_jacSite(m, d, jacp_.data(), jacr_.data(), foot_site_[f]);
    tau_.noalias() -= jacp_.transpose() * ff;
    tau_.noalias() -= jacr_.transpose() * mf;
  }

  // motors on the hinges only, within their range
  for (int a = 0; a < m->nu; ++a) {
    d->ctrl[a] = std::clamp(tau_[actuator_dof_[a]], ctrl_min_[a], ctrl_max_[a]);
  }
}

}  // namespace forcecap
