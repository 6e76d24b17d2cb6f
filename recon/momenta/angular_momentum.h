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
  // |dL/dt| below this counts as "near zero", N m: above the torque error of the COP accuracy at
  // rest (about 3 N m at 700 N).
  double still_torque_nm = 5.0;
  // |dL/dt| must stay under still_torque_nm this long before L decays, s (the paper's 0.05 s).
  double still_hold_s = 0.05;
  // Time constant of the decay once it acts, s (three frames).
  double decay_tau_s = 0.03;
  // Turns the decay off (for comparisons).
  bool decay = true;
  // Time constant of the high-pass that gives the output l_out, s (0: off): a horizontal COM error
  // is a constant torque bias, which the high-pass bounds to bias * tau instead of letting the
  // integral ramp. 0.2 s: the lowest MPJPE on scenarios/train (docs/algorithms.md, "Pipeline").
  double highpass_s = 0.2;
  // Source of the horizontal force m c''_xy: the input's com_acc (false; the pipeline gives the
  // ZMP filter's acceleration), or the second difference of the input's COM itself (true: the
  // paper's "horizontal force from the reconstructed COM"), zero until three frames are in.
  bool acc_from_com = false;
};

// One frame of input, world frame.
struct AngularMomentumInput {
  // each board's COP, m (ignored when unloaded)
  std::array<Eigen::Vector3d, kNumBoards> cop{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
  std::array<double, kNumBoards> fz{};            // each board's vertical load, N
  Eigen::Vector3d com = Eigen::Vector3d::Zero();      // COM estimate, m
  Eigen::Vector3d com_acc = Eigen::Vector3d::Zero();  // COM acceleration, m/s^2 (x, y used)
};

// The integrator's state after a step: the stage's Data.
struct AngularMomentumState {
  Eigen::Vector3d l = Eigen::Vector3d::Zero();       // about the COM, kg m^2/s (Eq. 3 integrated)
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // dL/dt of the last frame, N m
  std::array<Eigen::Vector3d, kNumBoards> force{Eigen::Vector3d::Zero(),
                                                 Eigen::Vector3d::Zero()};  // per board, N
  double still_s = 0;
  bool decaying = false;
  Eigen::Vector3d l_low = Eigen::Vector3d::Zero();  // low-passed l (highpass_s)
  Eigen::Vector3d l_out = Eigen::Vector3d::Zero();  // l minus l_low: the stage's output
  // acc_from_com: the COM of the last two frames and how many frames were taken (up to 2)
  std::array<Eigen::Vector2d, 2> com_prev{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero()};
  int com_frames = 0;
  Eigen::Vector2d com_acc = Eigen::Vector2d::Zero();  // the c''_xy used in the last step
};
using AngularMomentumData = AngularMomentumState;

// The constant part of the integrator of Eq. 3. Neither it nor a step allocates.
class AngularMomentumModel {
 public:
  // Throws std::invalid_argument for a non-positive mass, dt or decay time, or a negative
  // high-pass time.
  AngularMomentumModel(const AngularMomentumParams& params, double mass_kg);

  // Back to L = 0.
  void reset(AngularMomentumData& d) const { d = AngularMomentumData{}; }

  // One frame: L += dt * sum over loaded boards of (p_b - c) x F_b, then the decay rule, then the
  // high-pass into l_out. With acc_from_com, c''_xy = (c(t) - 2 c(t-1) + c(t-2)) / dt^2 of in.com
  // replaces in.com_acc.
  void step(AngularMomentumData& d, const AngularMomentumInput& in) const;

  const AngularMomentumParams& params() const { return params_; }

 private:
  AngularMomentumParams params_;
  double mass_;
  double decay_factor_;
};

// A model with its own data, for tools and tests that run the integrator alone.
class AngularMomentum {
 public:
  AngularMomentum(const AngularMomentumParams& params, double mass_kg) : model_(params, mass_kg) {}
  void reset() { model_.reset(data_); }
  void step(const AngularMomentumInput& in) { model_.step(data_, in); }
  const AngularMomentumState& state() const { return data_; }
  const AngularMomentumParams& params() const { return model_.params(); }

 private:
  AngularMomentumModel model_;
  AngularMomentumData data_;
};

}  // namespace forcecap
