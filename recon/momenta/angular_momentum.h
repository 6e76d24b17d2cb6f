// Angular momentum about the centre of mass from the boards (paper section 4.3, Eq. 3):
// dL/dt = (pL - c) x FL + (pR - c) x FR, integrated frame by frame and decayed to zero by the same
// rule as the vertical COM velocity: when dL/dt stays near zero for longer than a hold time.
//
// The boards measure only the vertical force and the COP of each board. The horizontal ground
// force comes from the reconstructed horizontal COM acceleration (Newton: F_xy = m c''_xy, gravity
// being vertical), split between the boards in proportion to their vertical loads, the split that
// a common friction-to-load ratio on both feet gives.
#pragma once

#include <array>

#include <Eigen/Core>

#include "recon/contract/samples.h"

namespace forcecap {

// Angular momentum integrator settings.
struct AngularMomentumParams {
  // Frame period, s.
  double dt = 0.01;
  // A board carrying less than this has no COP and takes no force, N.
  double min_board_load_n = 5.0;
  // |dL/dt| below this counts as "near zero", N m. The COP accuracy across boards (+-4.1 mm) at
  // 700 N gives about 3 N m of torque error at rest; 5 N m stays above that.
  double still_torque_nm = 5.0;
  // |dL/dt| must stay under still_torque_nm this long before L decays, s (the paper's 0.05 s).
  double still_hold_s = 0.05;
  // Time constant of the decay once it acts, s: three frames, quick enough that a spurious L is
  // gone within a tenth of a second of stillness.
  double decay_tau_s = 0.03;
  // Turns the decay off (for comparisons).
  bool decay = true;
};

// One frame of input, world frame.
struct AngularMomentumInput {
  // each board's COP, m (ignored when unloaded)
  std::array<Eigen::Vector3d, kNumBoards> cop{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, kNumBoards> fz{};            // each board's vertical load, N
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // COM estimate, m
  Eigen::Vector3d com_acc = Eigen::Vector3d::Zero();  // COM acceleration, m/s^2 (x, y used)
};

// The integrator's state after a step.
struct AngularMomentumState {
  Eigen::Vector3d l = Eigen::Vector3d::Zero();       // about the COM, kg m^2/s
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // dL/dt of the last frame, N m
  std::array<Eigen::Vector3d, kNumBoards> force{Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero()};  // per board, N
  double still_s = 0;
  bool decaying = false;
};

// Integrator of Eq. 3. Allocates nothing after construction.
class AngularMomentum {
 public:
  // Throws std::invalid_argument for a non-positive mass, dt or decay time.
  AngularMomentum(const AngularMomentumParams& params, double mass_kg);

  // Back to L = 0.
  void reset();

  // One frame: L += dt * sum over loaded boards of (p_b - c) x F_b, then the decay rule.
  void step(const AngularMomentumInput& in);

  const AngularMomentumState& state() const { return state_; }
  const AngularMomentumParams& params() const { return params_; }

 private:
  const AngularMomentumParams params_;
  const double mass_;
  const double decay_factor_;
  AngularMomentumState state_;
};

}  // namespace forcecap
