// The simulated subject's muscles: joint torques that make the humanoid follow a reference motion
// on its own two feet. Computed-torque tracking in the full floating-base space, with the root's
// share of the inverse dynamics handed to the supporting feet as contact wrenches (which turns the
// root and COM feedback into load shifts between the feet and ankle and hip strategies). Design: docs/rig.md, "Controller".
//
// Nothing acts on the root but gravity and contacts: the controller only writes d->ctrl (one motor
// per hinge, clamped to the motor's range).
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <mujoco/mujoco.h>

#include "recon/body/humanoid.h"
#include "sim/reference.h"

namespace forcecap {

// Gains as bandwidths (rad/s) of critically damped second-order error dynamics: acceleration
// gains kp = omega^2, kd = 2 zeta omega, scaled to the subject by the mass matrix.
struct ControllerConfig {
  double joint_omega = 20;      // hinge tracking: upper body and swinging legs
  double joint_zeta = 1.0;
  double stance_omega = 6;      // hinges of a supporting leg (a closed chain through the floor)
  double root_omega = 8;        // root height and orientation
  double root_zeta = 1.0;
  double com_omega = 6;         // horizontal COM (balance)
  double com_zeta = 1.0;
  double friction = 0.8;        // friction cone assumed when shaping the foot forces
  double cop_margin = 0.9;      // planned COP kept within this fraction of the foot half-sizes
  double moment_lever = 0.05;   // m: a foot moment costs as much as a force at this lever
};

// One controller for one model and one reference. The reference is preprocessed once (velocities,
// accelerations and COM by central differences); step() allocates nothing.
class TrackingController {
 public:
  // The model must be the rig scene of this humanoid (sim/scene.h) with nq equal to the
  // reference's qpos size. Throws std::invalid_argument otherwise.
  TrackingController(const mjModel* m, const Humanoid& humanoid, const ReferenceMotion& reference,
                     const ControllerConfig& config = {});

  // Writes d->ctrl for the state in d at time d->time. d must hold the position and velocity
  // stages of that state (mj_step1 or mj_forward). Leaves d->subtree_linvel and
  // d->subtree_angmom computed for that state (mj_subtreeVel), which the rig reads.
  void step(const mjModel* m, mjData* d);

  // Reference qpos and qvel at time t (vectors of size nq and nv).
  void reference_state(double t, Eigen::Ref<Eigen::VectorXd> qpos, Eigen::Ref<Eigen::VectorXd> qvel) const;
  // Reference COM at time t.
  Eigen::Vector3d reference_com(double t) const;
  const ControllerConfig& config() const { return config_; }

 private:
  void interpolate(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> v,
                   Eigen::Ref<Eigen::VectorXd> a, Eigen::Vector3d* c, Eigen::Vector3d* cd,
                   std::array<bool, 2>* support) const;

  ControllerConfig config_;
  int nq_ = 0, nv_ = 0, pelvis_ = -1;
  std::array<int, 2> foot_site_{{-1, -1}};
  std::array<int, 2> foot_body_{{-1, -1}};
  Eigen::Vector2d foot_half_{0, 0};  // half length, half width of the sole
  std::vector<int> actuator_dof_;    // dof driven by each actuator
  std::vector<int> dof_leg_;         // leg (0 left, 1 right) of each dof, -1 elsewhere
  Eigen::VectorXd ctrl_min_, ctrl_max_;

  // preprocessed reference, one entry per frame
  double dt_ = 0.01;
  std::vector<Eigen::VectorXd> q_ref_, v_ref_, a_ref_;
  std::vector<Eigen::Vector3d> c_ref_, cd_ref_;
  std::vector<std::array<bool, 2>> support_;

  // scratch, sized once
  Eigen::VectorXd q_, v_, a_, err_, qacc_des_, tau_, tmp_;
  Eigen::Vector3d c_, cd_;
  std::array<bool, 2> support_now_{{true, true}};
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> jacp_, jacr_;
};

}  // namespace forcecap
